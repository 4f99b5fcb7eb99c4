// Quality of single-image decomposition on the ground-truth sets: the solver of issue 3 and the
// two baselines side by side, with every option of the solver settable for tuning.
//
//   bench_intrinsic_image --data DIR [--sets mit,room] [--methods meka,retinex,constant]
//                         [--split all|train|test] [--threads N] [--verbose] [key=value ...]
//
// Splits, for tuning on one part and reporting on the other: MIT objects by Barron & Malik's
// train/test lists (of the 15 objects present, 10 train and 5 test); the room's 8 frames with
// ground truth alternately (frames 0, 10, 20, 30 train; 5, 15, 25, 35 test).
//
// key=value sets a solver option (w_p w_g w_m w_c p delta floor bin sharpness levels irls pcg
// tile min_side aux=flipflop|corrected) or a Retinex threshold (rg rc). Prints one markdown table
// per set: mean over images of grey LMSE of albedo and shading, their mean (the MIT score), and
// si-MSE of both layers.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "bench_data.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/eval/decomposition_errors.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/solver/baselines.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;

namespace {

struct Sample {
  std::string name;
  ImageF image, albedo, shading, mask;
};

bool in_split(const std::string& split, bool is_train) {
  return split == "all" || (split == "train") == is_train;
}

// MIT intrinsic objects: linear 16-bit PNGs (the input is the diffuse image).
std::vector<Sample> load_mit(const fs::path& root, const std::string& split) {
  static const std::vector<std::string> kTrain = {"apple", "box", "cup1", "dinosaur", "frog1",
                                                  "panther", "paper1", "phone", "squirrel", "teabag2"};
  std::vector<Sample> samples;
  std::vector<fs::path> objects;
  for (const auto& entry : fs::directory_iterator(root / "mit-intrinsic"))
    if (entry.is_directory()) objects.push_back(entry.path());
  std::sort(objects.begin(), objects.end());
  for (const fs::path& dir : objects) {
    const bool train = std::find(kTrain.begin(), kTrain.end(), dir.filename().string()) != kTrain.end();
    if (!in_split(split, train)) continue;
    Sample s;
    s.name = dir.filename().string();
    s.image = io::read_rgb(dir / "diffuse.png", ColorEncoding::kLinear);
    s.albedo = io::read_rgb(dir / "reflectance.png", ColorEncoding::kLinear);
    s.shading = io::read_image(dir / "shading.png", ColorEncoding::kLinear);
    s.mask = io::read_mask(dir / "mask.png");
    samples.push_back(std::move(s));
  }
  return samples;
}

// The rendered room's frames that have ground truth; channels clipped in the 8-bit input are
// left out (the product identity does not hold there).
std::vector<Sample> load_room(const fs::path& root, const std::string& split) {
  const fs::path dir = root / "synth-room";
  std::vector<fs::path> frames;
  for (const auto& entry : fs::directory_iterator(dir / "albedo")) frames.push_back(entry.path());
  std::sort(frames.begin(), frames.end());
  std::vector<Sample> samples;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!in_split(split, i % 2 == 0)) continue;
    const fs::path& albedo = frames[i];
    Sample s;
    s.name = albedo.stem().string();
    s.image = io::read_rgb(dir / "rgb" / (s.name + ".png"));
    s.albedo = io::read_rgb(albedo);
    s.shading = io::read_rgb(dir / "shading" / albedo.filename());
    s.mask = ImageF(s.image.width(), s.image.height(), 1, 1.0f);
    for (std::size_t k = 0; k < s.image.pixel_count(); ++k)
      for (int c = 0; c < 3; ++c)
        if (s.image.data()[3 * k + c] >= 1.0f) s.mask.data()[k] = 0.0f;
    samples.push_back(std::move(s));
  }
  return samples;
}

bool set_option(const std::string& key, const std::string& value, solver::IntrinsicOptions& o,
                solver::RetinexOptions& r) {
  const float v = value == "flipflop" || value == "corrected" ? 0.0f : std::stof(value);
  if (key == "w_p") o.w_sparsity = v;
  else if (key == "w_g") o.w_global = v;
  else if (key == "w_m") o.w_shading = v;
  else if (key == "w_c") o.w_chroma = v;
  else if (key == "p") o.p = v;
  else if (key == "delta") o.delta = v;
  else if (key == "floor") o.shading_floor = v;
  else if (key == "bin") o.chroma_bin_size = v;
  else if (key == "sharpness") o.chroma_sharpness = v;
  else if (key == "levels") o.levels = static_cast<int>(v);
  else if (key == "irls") o.irls_iterations = static_cast<int>(v);
  else if (key == "pcg") o.pcg_iterations = static_cast<int>(v);
  else if (key == "tile") o.tile_size = static_cast<int>(v);
  else if (key == "min_side") o.min_level_side = static_cast<int>(v);
  else if (key == "aux")
    o.auxiliary_update = value == "corrected" ? solver::AuxiliaryUpdate::kFlipFlopWithStrokeCorrection
                                              : solver::AuxiliaryUpdate::kFlipFlop;
  else if (key == "rg") r.threshold_gray = v;
  else if (key == "rc") r.threshold_color = v;
  else return false;
  return true;
}


}  // namespace

int main(int argc, char** argv) {
  fs::path data;
  constexpr const char* kUsage =
      "usage: bench_intrinsic_image --data DIR [--sets mit,room] [--methods meka,retinex,constant]\n"
      "                             [--split all|train|test] [--threads N] [--verbose] [key=value ...]\n"
      "--data DIR: a data folder holding the sets named by --sets:\n"
      "  mit-intrinsic/<object>/{diffuse,reflectance,shading,mask}.png  (MIT Intrinsic Images, 16-bit linear)\n"
      "  synth-room/rgb/<t>.png with albedo/<t>.exr, shading/<t>.exr      (rendered room, ground-truth frames)\n"
      "key=value: a solver option (w_p w_g w_m w_c p delta floor bin sharpness levels irls pcg tile\n"
      "  min_side aux=flipflop|corrected) or a Retinex threshold (rg rc).\n";
  std::vector<std::string> sets = {"mit", "room"}, methods = {"meka", "retinex", "constant"};
  bool verbose = false;
  std::string subset = "all";
  solver::IntrinsicOptions options;
  solver::RetinexOptions retinex;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--data" && i + 1 < argc) data = argv[++i];
    else if (arg == "--help" || arg == "-h") return print_usage(kUsage);
    else if (arg == "--sets" && i + 1 < argc) sets = split_commas(argv[++i]);
    else if (arg == "--methods" && i + 1 < argc) methods = split_commas(argv[++i]);
    else if (arg == "--threads" && i + 1 < argc) set_thread_count(std::atoi(argv[++i]));
    else if (arg == "--verbose") verbose = true;
    else if (arg == "--split" && i + 1 < argc) subset = argv[++i];
    else if (const auto eq = arg.find('='); eq != std::string::npos && set_option(arg.substr(0, eq), arg.substr(eq + 1), options, retinex)) continue;
    else {
      std::fprintf(stderr, "bench_intrinsic_image: unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  std::vector<std::string> needed;
  for (const std::string& set : sets) needed.push_back(set == "mit" ? "mit-intrinsic" : "synth-room");
  if (!check_data_folder("bench_intrinsic_image", data, needed)) return 2;
  options.validate();
  std::printf("solver options: %s\n", options.to_string().c_str());
  for (const std::string& set : sets) {
    const std::vector<Sample> samples = set == "mit" ? load_mit(data, subset) : load_room(data, subset);
    std::printf("\n### %s, %s split (%zu images)\n\n", set.c_str(), subset.c_str(), samples.size());
    std::printf("| method | LMSE albedo | LMSE shading | MIT score | si-MSE albedo | si-MSE shading | ms/image |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (const std::string& method : methods) {
      double la = 0, ls = 0, score = 0, sa = 0, ss = 0, ms = 0;
      for (const Sample& s : samples) {
        solver::IntrinsicProblem problem;
        problem.image = s.image;
        problem.mask = s.mask;
        const solver::IntrinsicResult result = method == "meka"      ? solver::decompose(problem, options)
                                               : method == "retinex" ? solver::color_retinex(problem, retinex)
                                                                     : solver::constant_shading(problem);
        const eval::DecompositionErrors e =
            eval::evaluate_decomposition(s.albedo, s.shading, result.albedo, result.shading, s.mask);
        la += e.lmse.albedo_lmse;
        ls += e.lmse.shading_lmse;
        score += e.lmse.lmse;
        sa += e.albedo_si_mse;
        ss += e.shading_si_mse;
        ms += 1000.0 * result.summary.total_seconds;
        if (verbose)
          std::printf("|   %s %s | %.4f | %.4f | %.4f | %.5f | %.5f | %.0f |\n", method.c_str(), s.name.c_str(),
                      e.lmse.albedo_lmse, e.lmse.shading_lmse, e.lmse.lmse, e.albedo_si_mse, e.shading_si_mse,
                      1000.0 * result.summary.total_seconds);
      }
      const double n = static_cast<double>(samples.size());
      std::printf("| %s | %.4f | %.4f | %.4f | %.5f | %.5f | %.0f |\n", method.c_str(), la / n, ls / n, score / n,
                  sa / n, ss / n, ms / n);
      std::fflush(stdout);
    }
  }
  return 0;
}
