// Coherent intrinsic images of photo collections (Laffont et al. 2012) against ground truth,
// side by side with the single-image solver and Color Retinex on the same photos, plus the
// end-to-end time per stage.
//
//   bench_collection [--data DIR] [--set facade|synth] [--decompose N] [--max-size 640]
//                    [--threads 2] [--footprint R] [--encoding srgb|gamma2.2] [--out DIR]
//                    [--solver auto|cholmod|cg] [--compare-solvers 0|1]
//                    [--cg-tolerance 1e-5] [--sweep-cg-tolerance 1e-3] [--init-cg-tolerance 1e-2]
//                    [--coarse-spacing 12] [--cell-spacing 48] [--cell-min-pairs-per-pixel 0.1]
//                    [--baselines 0|1] [--grey-target single-image|luminance|truth] [--grey-weight 1e-3]
//                    [--pair-inlier-exponent 4] [--pair-weight 1] [--coherence-weight 10] [--epsilon 1e-6]
//                    [--dense-truth STRIDE] [--reference-rows 0|1] [--stabilised-rows 0|1]
//                    [--per-photo 0|1] [--ao 0|1]
//
// facade: DIR/synth-facade of --data DIR, required for this set (path-traced, real-COLMAP sparse
//   model in sparse/0); the first N of its ground-truth views are decomposed, every photo is used
//   for the ratios.
// synth:  a facade collection rendered by the synth module (12 views, exact COLMAP model) into
//   a temporary folder; the first N views are decomposed.
// Prints markdown tables: mean over the decomposed photos of the grey LMSE (Grosse et al. 2009)
// of reflectance and illumination and their mean, on surface pixels (ground-truth albedo > 0);
// the cross-view spread of log-albedo at the model's 3D points, at the pixels where the
// decomposed photos see them (after one log offset per photo, eval::cross_view_coherence); the
// time of each stage of the collection method.
// --compare-solvers 1: solves the illumination systems of the same points and pairs again with
//   CHOLMOD and with preconditioned CG, and prints the time of each, the peak memory after each
//   and the largest difference between the two illuminations (relative to the largest value).
// --cg-tolerance, --sweep-cg-tolerance, --init-cg-tolerance, --coarse-spacing, --cell-spacing,
//   --cell-min-pairs-per-pixel: LinearSolverOptions of the collection method, to measure their
//   effect; --baselines 0 leaves out the single-image solver and Color Retinex rows.
// --stabilised-rows 1 adds the single-image solver with the collection's reflectance as its
//   stabilisation model (eq. 8 of the video method, confidence 1, w_stab 1 and 10): a
//   regularised reflectance layer from the collection's result, not the paper's image /
//   illumination.
// --grey-target, --grey-weight, --pair-inlier-exponent, --pair-weight, --coherence-weight,
//   --epsilon: IlluminationOptions::grey_target, grey_weight, pair_inlier_exponent,
//   pairwise_weight, coherence_weight and epsilon. --grey-target truth gives each decomposed photo
//   its true shading as the shading prior (GreyTarget::kShadingPrior): what a perfect
//   single-image prior would bring. --reference-rows 1 adds, as a scale for the LMSE, the true
//   illumination box-blurred over 3x3, 5x5 and 9x9 pixels with albedo = photo / it (the renders
//   carry Monte-Carlo noise in the image and in the true shading alike, so a smooth
//   illumination leaves it in the albedo).
// --dense-truth STRIDE (facade): instead of the COLMAP model, the true cameras (sparse_gt) and
//   dense points from the rendered depth maps, every STRIDE px (what a perfect dense
//   reconstruction would give; loaded as fused.ply + .vis through LoadOptions::dense_points).
// --per-photo 1 also prints each method's two LMSE for each decomposed photo.
// --ao 1: the ratios corrected for ambient occlusion (eq. 4, CoherentOptions::ambient_occlusion).
// Also prints, over the reliable pairs, how far the estimated ratios and each method's albedo
// ratios are from the true albedo ratios.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_data.hpp"
#include "intrinsic/collection/coherent_decomposition.hpp"
#include "intrinsic/collection/collection_loader.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/eval/cross_view_coherence.hpp"
#include "intrinsic/eval/lmse.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/ply.hpp"
#include "intrinsic/solver/baselines.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/writers.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;
using Clock = std::chrono::steady_clock;

namespace {

struct Method {
  std::string name;
  std::vector<ImageF> albedo, shading;
  double seconds = 0.0;
};

ImageF mask_of(const ImageF& albedo) {
  ImageF mask(albedo.width(), albedo.height(), 1, 0.0f);
  for (std::size_t i = 0; i < albedo.pixel_count(); ++i) {
    const float* a = albedo.data() + 3 * i;
    mask.data()[i] = a[0] + a[1] + a[2] > 0.0f ? 1.0f : 0.0f;
  }
  return mask;
}

// A ground-truth layer (albedo/ or shading/) of a photo, at the photo's working geometry.
ImageF truth_layer(const fs::path& folder, const io::ColmapModel& model, const collection::CollectionPhoto& photo,
                   const std::string& layer) {
  return collection::to_working_geometry(
      io::read_rgb(folder / layer / (fs::path(photo.name).stem().string() + ".exr")),
      model.cameras.at(model.images.at(photo.image_id).camera_id), photo);
}

// Mean over the 2r+1 pixels along x (or y) clipped to the image, per channel.
ImageF box_blur_axis(const ImageF& image, int r, bool along_x) {
  ImageF out = image;
  const int w = image.width(), h = image.height(), n = along_x ? w : h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int at = along_x ? x : y, first = std::max(0, at - r), last = std::min(n - 1, at + r);
      for (int c = 0; c < image.channels(); ++c) {
        double sum = 0.0;
        for (int i = first; i <= last; ++i) sum += along_x ? image(i, y, c) : image(x, i, c);
        out(x, y, c) = static_cast<float>(sum / (last - first + 1));
      }
    }
  return out;
}

// Mean over the (2r+1)² window clipped to the image, per channel.
ImageF box_blur(const ImageF& image, int r) { return box_blur_axis(box_blur_axis(image, r, true), r, false); }

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five;
  in >> one >> five;
  return one + " / " + five;
}

double peak_memory_gb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB
}

// The illumination solve of the same points and pairs with each linear solver.
void compare_solvers(const collection::PhotoCollection& photos, const collection::CoherentResult& result,
                     const collection::CoherentOptions& options) {
  std::printf("\n| linear solver | setup s | init s | sweeps s | illumination total s | CG iterations | peak RSS GB |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::vector<std::vector<ImageF>> solutions;
  for (const auto kind : {collection::LinearSolverKind::kConjugateGradient, collection::LinearSolverKind::kCholmod}) {
    collection::IlluminationOptions illumination = options.illumination;
    illumination.linear_solver.kind = kind;
    const Clock::time_point start = Clock::now();
    collection::IlluminationResult solved =
        collection::solve_illumination(photos, result.summary.resampling.selected, result.ratios, illumination);
    const double total = seconds_since(start);
    double sweeps = 0.0;
    for (const double s : solved.summary.sweep_seconds) sweeps += s;
    std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %ld | %.2f |\n",
                kind == collection::LinearSolverKind::kCholmod ? "CHOLMOD (factorised once)" : "two-level PCG",
                solved.summary.setup_seconds, solved.summary.init_seconds, sweeps, total, solved.summary.cg_iterations,
                peak_memory_gb());
    solutions.push_back(std::move(solved.illumination));
  }
  double largest = 0.0, difference = 0.0;
  for (std::size_t k = 0; k < solutions[0].size(); ++k)
    for (std::size_t i = 0; i < solutions[0][k].size(); ++i) {
      largest = std::max(largest, std::abs(static_cast<double>(solutions[1][k].data()[i])));
      difference = std::max(difference, std::abs(static_cast<double>(solutions[0][k].data()[i] - solutions[1][k].data()[i])));
    }
  std::printf("\nmax |S_pcg - S_cholmod| / max |S_cholmod| = %.3g\n", difference / largest);
}

// The points a perfect multi-view stereo would give: every `stride`-th pixel of every view's
// rendered depth map, back-projected with the true camera, seen by the views whose depth map
// agrees with it within 1% (occlusion by depth test); written as COLMAP's fused.ply and
// fused.ply.vis (indices into the model's images in file order).
fs::path write_dense_truth(const fs::path& folder, const io::ColmapModel& model, int stride, const fs::path& out) {
  const std::vector<std::uint32_t> ids = model.ordered_image_ids();
  std::vector<ImageF> depth;
  for (const std::uint32_t id : ids) {
    const fs::path name = fs::path(model.images.at(id).name).stem();
    depth.push_back(io::read_depth(folder / "depth" / (name.string() + ".png"), 1000.0));
  }
  std::vector<PinholeCamera> cameras;
  std::vector<Rigid3d> camera_from_world;
  for (const std::uint32_t id : ids) {
    cameras.push_back(model.cameras.at(model.images.at(id).camera_id).pinhole());
    camera_from_world.push_back(model.images.at(id).camera_from_world);
  }
  io::PlyMesh mesh;
  std::vector<std::vector<std::uint32_t>> vis;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const Rigid3d world_from_camera = model.images.at(ids[i]).world_from_camera();
    for (int y = stride / 2; y < depth[i].height(); y += stride)
      for (int x = stride / 2; x < depth[i].width(); x += stride) {
        const float z = depth[i](x, y, 0);
        if (!(z > 0.0f)) continue;
        const Eigen::Vector3d w = world_from_camera * cameras[i].unproject(static_cast<float>(x), static_cast<float>(y), z).cast<double>();
        std::vector<std::uint32_t> v;
        for (std::size_t k = 0; k < ids.size(); ++k) {
          const Eigen::Vector3f c = (camera_from_world[k] * w).cast<float>();
          if (c.z() <= 0.0f) continue;
          const Eigen::Vector2f pixel = cameras[k].project(c);
          if (!cameras[k].contains(pixel)) continue;
          const float d = depth[k](static_cast<int>(std::lround(pixel.x())), static_cast<int>(std::lround(pixel.y())), 0);
          if (d > 0.0f && std::abs(d - c.z()) < 0.01f * c.z()) v.push_back(static_cast<std::uint32_t>(k));
        }
        if (v.size() < 2) continue;
        mesh.positions.push_back(w.cast<float>());
        vis.push_back(std::move(v));
      }
  }
  io::write_ply(out, mesh);
  std::ofstream f(out.string() + ".vis", std::ios::binary | std::ios::trunc);
  const std::uint64_t n = vis.size();
  f.write(reinterpret_cast<const char*>(&n), 8);
  for (const auto& v : vis) {
    const std::uint32_t m = static_cast<std::uint32_t>(v.size());
    f.write(reinterpret_cast<const char*>(&m), 4);
    f.write(reinterpret_cast<const char*>(v.data()), 4 * m);
  }
  if (!f) throw std::runtime_error("cannot write " + out.string() + ".vis");
  std::printf("dense points from the true depth: %zu (every %d px of %zu views)\n", vis.size(), stride, ids.size());
  return out;
}

// |log(A(q)/A(p)) − estimate| per channel over the reliable pairs and the decomposed photos
// that see both points, against the true albedo A at the points' pixels, sorted; the estimate
// is the pair's ratio (albedo empty) or the same log ratio of an estimated albedo.
std::vector<double> pair_ratio_errors(const collection::PhotoCollection& photos,
                                      std::span<const collection::PairRatio> ratios,
                                      const std::vector<ImageF>& truth_albedo, const std::vector<ImageF>& albedo) {
  const std::vector<int> slots = collection::decomposed_slots(photos);
  std::vector<double> errors;
  for (const collection::PairRatio& pair : ratios)
    for (const collection::PointObservation& p : photos.observations[pair.p]) {
      if (slots[p.photo] < 0) continue;
      for (const collection::PointObservation& q : photos.observations[pair.q]) {
        if (q.photo != p.photo) continue;
        const ImageF& truth = truth_albedo[slots[p.photo]];
        for (int c = 0; c < 3; ++c) {
          const double tp = truth.data()[p.pixel * 3 + c], tq = truth.data()[q.pixel * 3 + c];
          if (tp <= 0.0 || tq <= 0.0) continue;
          double estimate = pair.log_ratio[c];
          if (!albedo.empty()) {
            const ImageF& a = albedo[slots[p.photo]];
            const double ap = a.data()[p.pixel * 3 + c], aq = a.data()[q.pixel * 3 + c];
            if (ap <= 0.0 || aq <= 0.0) continue;
            estimate = std::log(aq / ap);
          }
          errors.push_back(std::abs(std::log(tq / tp) - estimate));
        }
      }
    }
  std::sort(errors.begin(), errors.end());
  return errors;
}

void print_pair_ratio_errors(const char* what, const std::vector<double>& errors) {
  if (errors.empty()) return;
  std::printf("| %s | %.4f | %.4f | %zu |\n", what, errors[errors.size() / 2], errors[errors.size() * 9 / 10],
              errors.size());
}

using Args = std::map<std::string, std::string>;

// The options and their defaults; nullopt after --help, or with the exit code's message printed.
std::optional<Args> parse_args(int argc, char** argv, int& exit_code) {
  Args args = {{"--data", ""}, {"--set", "facade"}, {"--decompose", "10"},
               {"--max-size", "640"}, {"--threads", "2"}, {"--footprint", "1"},
               {"--encoding", "srgb"}, {"--out", ""},
               {"--solver", "auto"}, {"--compare-solvers", "0"},
               {"--cg-tolerance", "1e-5"}, {"--sweep-cg-tolerance", "1e-3"},
               {"--init-cg-tolerance", "1e-2"},
               {"--coarse-spacing", "12"}, {"--cell-spacing", "48"}, {"--cell-min-pairs-per-pixel", "0.1"},
               {"--baselines", "1"}, {"--dense-truth", "0"},
               {"--reference-rows", "0"}, {"--stabilised-rows", "0"}, {"--per-photo", "0"}, {"--ao", "0"},
               {"--grey-target", "single-image"}, {"--grey-weight", "1e-3"},
               {"--pair-inlier-exponent", "4"}, {"--pair-weight", "1"},
               {"--coherence-weight", "10"}, {"--epsilon", "1e-6"}};
  for (int i = 1; i < argc; i += 2) {
    const std::string option = argv[i];
    if (option == "--help" || option == "-h") {
      std::printf("Usage: bench_collection [--OPTION VALUE]...\nOptions and their defaults:\n");
      for (const auto& [name, value] : args) std::printf("  %s %s\n", name.c_str(), value.empty() ? "''" : value.c_str());
      std::printf("--data DIR (required for --set facade): a data folder holding synth-facade/ (images/, a COLMAP\n"
                  "  model in sparse/0, the exact cameras in sparse_gt/, ground-truth albedo/ and shading/ EXRs\n"
                  "  and depth/). --set synth renders its collection and reads no data.\n");
      exit_code = 0;
      return std::nullopt;
    }
    if (!args.contains(option) || i + 1 == argc) {
      std::fprintf(stderr, "%s option %s (--help lists them)\n", args.contains(option) ? "no value for" : "unknown",
                   option.c_str());
      exit_code = 2;
      return std::nullopt;
    }
    args[option] = argv[i + 1];
  }
  return args;
}

// Where a set's photos, model and ground truth are, and which views are decomposed.
struct DataSet {
  fs::path folder, model_dir;
  std::vector<std::string> truth_views;  // sorted, the first --decompose of them
  std::optional<fs::path> temporary;     // the rendered set's folder, removed at the end
};

// nullopt when the data folder lacks what the set needs (the message printed).
std::optional<DataSet> prepare_set(Args& args) {
  DataSet set;
  if (args["--set"] == "facade") {
    set.folder = fs::path(args["--data"]) / "synth-facade";
    set.model_dir = set.folder / "sparse" / "0";
    if (!check_data_folder("bench_collection", args["--data"],
                           {"synth-facade/images", "synth-facade/sparse/0", "synth-facade/albedo", "synth-facade/shading"}))
      return std::nullopt;
    for (const auto& entry : fs::directory_iterator(set.folder / "albedo"))
      set.truth_views.push_back(entry.path().stem().string());
  } else {
    set.temporary = fs::temp_directory_path() / "intrinsic-bench-collection";
    set.folder = *set.temporary;
    set.model_dir = set.folder / "sparse";
    const Clock::time_point start = Clock::now();
    const std::vector<synth::CollectionView> views = synth::facade_views(12);
    synth::write_photo_collection(set.folder, synth::facade_scene(), synth::facade_camera(), views);
    std::printf("rendered the synth collection in %.1f s\n", seconds_since(start));
    for (const auto& view : views) set.truth_views.push_back(view.name);
  }
  std::sort(set.truth_views.begin(), set.truth_views.end());
  set.truth_views.resize(std::min<std::size_t>(set.truth_views.size(), std::stoul(args["--decompose"])));
  if (args["--dense-truth"] != "0") set.model_dir = set.folder / "sparse_gt";
  return set;
}

// The collection method's options from the command line.
collection::CoherentOptions collection_options(Args& args) {
  collection::CoherentOptions options;
  collection::IlluminationOptions& illumination = options.illumination;
  illumination.footprint_radius = std::stoi(args["--footprint"]);
  illumination.grey_weight = std::stod(args["--grey-weight"]);
  illumination.pair_inlier_exponent = std::stod(args["--pair-inlier-exponent"]);
  illumination.pairwise_weight = std::stod(args["--pair-weight"]);
  illumination.coherence_weight = std::stod(args["--coherence-weight"]);
  illumination.epsilon = std::stod(args["--epsilon"]);
  // "truth": each photo's true shading as the shading prior (prepared by the caller).
  illumination.grey_target = args["--grey-target"] == "truth" ? collection::GreyTarget::kShadingPrior
                                                               : collection::parse_grey_target(args["--grey-target"]);
  options.ambient_occlusion = args["--ao"] == "1";
  collection::LinearSolverOptions& linear = illumination.linear_solver;
  linear.kind = collection::parse_linear_solver_kind(args["--solver"]);
  linear.cg_tolerance = std::stod(args["--cg-tolerance"]);
  linear.sweep_cg_tolerance = std::stod(args["--sweep-cg-tolerance"]);
  linear.init_cg_tolerance = std::stod(args["--init-cg-tolerance"]);
  linear.coarse_spacing = std::stoi(args["--coarse-spacing"]);
  linear.cell_spacing = std::stoi(args["--cell-spacing"]);
  linear.cell_min_pairs_per_pixel = std::stod(args["--cell-min-pairs-per-pixel"]);
  return options;
}

// The single-image solver and Color Retinex on each photo alone.
void add_baselines(const std::vector<ImageF>& radiance, std::vector<Method>& methods) {
  for (const std::string name : {"single-image solver", "Color Retinex"}) {
    Method m{name, {}, {}, 0.0};
    const Clock::time_point start = Clock::now();
    for (const ImageF& image : radiance) {
      solver::IntrinsicProblem problem;
      problem.image = image;
      const solver::IntrinsicResult r =
          name == "Color Retinex" ? solver::color_retinex(problem) : solver::decompose(problem);
      m.albedo.push_back(r.albedo);
      m.shading.push_back(r.shading);
    }
    m.seconds = seconds_since(start);
    methods.push_back(std::move(m));
  }
}

// The single-image solver stabilised towards the collection's reflectance (eq. 8 of the video
// method, confidence 1).
void add_stabilised(const std::vector<ImageF>& radiance, const collection::CoherentResult& result,
                    std::vector<Method>& methods) {
  for (const float w_stab : {1.0f, 10.0f}) {
    Method m{"single-image solver, collection reflectance as its model, w_stab " + std::to_string(static_cast<int>(w_stab)),
             {}, {}, 0.0};
    const Clock::time_point start = Clock::now();
    solver::IntrinsicOptions solver_options;
    solver_options.w_stab = w_stab;
    for (std::size_t k = 0; k < radiance.size(); ++k) {
      solver::IntrinsicProblem problem;
      problem.image = radiance[k];
      problem.reflectance_model = log_image(result.albedo[k]);
      problem.model_confidence = ImageF(radiance[k].width(), radiance[k].height(), 1, 1.0f);
      const solver::IntrinsicResult r = solver::decompose(problem, solver_options);
      m.albedo.push_back(r.albedo);
      m.shading.push_back(r.shading);
    }
    m.seconds = seconds_since(start);
    methods.push_back(std::move(m));
  }
}

// The true illumination box-blurred, with albedo = photo / it: a scale for the LMSE.
void add_reference_rows(const std::vector<ImageF>& radiance, const std::vector<ImageF>& truth_shading,
                        std::vector<Method>& methods) {
  for (const int r : {1, 2, 4}) {
    Method m{"true illumination, " + std::to_string(2 * r + 1) + "x" + std::to_string(2 * r + 1) + " box blur", {}, {}, 0.0};
    for (std::size_t k = 0; k < radiance.size(); ++k) {
      m.shading.push_back(box_blur(truth_shading[k], r));
      m.albedo.push_back(collection::reflectance_from_illumination(radiance[k], m.shading.back()));
    }
    methods.push_back(std::move(m));
  }
}

// Where each decomposed (resized) photo sees the model's points: the same pixels for every method.
std::vector<eval::PointTrack> tracks_at_working_geometry(const collection::PhotoCollection& photos) {
  const std::vector<int> slots = collection::decomposed_slots(photos);
  std::vector<eval::PointTrack> tracks;
  for (const auto& observations : photos.observations) {
    eval::PointTrack track;
    for (const collection::PointObservation& o : observations) {
      if (slots[o.photo] < 0) continue;
      const int width = photos.photos[o.photo].camera.width;
      track.observations.push_back(
          {slots[o.photo], Eigen::Vector2f(static_cast<float>(o.pixel % width), static_cast<float>(o.pixel / width))});
    }
    if (track.observations.size() >= 2) tracks.push_back(std::move(track));
  }
  return tracks;
}

// Each method's mean LMSE over the photos and its cross-view spread, one table row each.
void print_scores(const collection::PhotoCollection& photos, const std::vector<Method>& methods,
                  const std::vector<ImageF>& truth_albedo, const std::vector<ImageF>& truth_shading,
                  const std::vector<ImageF>& masks, bool per_photo) {
  const std::vector<eval::PointTrack> tracks = tracks_at_working_geometry(photos);
  std::printf("| method | LMSE reflectance | LMSE illumination | mean | cross-view spread (aligned) | raw | seconds |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Method& m : methods) {
    double a = 0.0, s = 0.0;
    for (std::size_t k = 0; k < m.albedo.size(); ++k) {
      const eval::MitScore score = eval::mit_score(truth_albedo[k], truth_shading[k], m.albedo[k], m.shading[k], masks[k]);
      a += score.albedo_lmse;
      s += score.shading_lmse;
      if (per_photo)
        std::printf("  %s %s: %.4f %.4f\n", m.name.c_str(), photos.photos[photos.decomposed[k]].name.c_str(),
                    score.albedo_lmse, score.shading_lmse);
    }
    a /= static_cast<double>(m.albedo.size());
    s /= static_cast<double>(m.albedo.size());
    const eval::CrossViewCoherence coherence = eval::cross_view_coherence(m.albedo, tracks);
    std::printf("| %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.1f |\n", m.name.c_str(), a, s, 0.5 * (a + s),
                coherence.scale_aligned.mean, coherence.raw.mean, m.seconds);
  }
}

void print_stages(const collection::CoherentSummary& summary, double load_seconds, double end_to_end) {
  std::printf("\nTable 1: %s\n", summary.brief().c_str());
  std::printf("%s\n\n| stage | seconds |\n|---|---|\n| load photos and model | %.2f |\n", summary.illumination.brief().c_str(),
              load_seconds);
  for (const auto& [stage, seconds] : summary.stage_seconds) std::printf("| %s | %.2f |\n", stage.c_str(), seconds);
  std::printf("| **end to end** | **%.2f** |\n\nenergy per sweep:", end_to_end);
  for (const double e : summary.illumination.energy) std::printf(" %.6g", e);
  std::printf("\n");
}

void write_layers(const fs::path& folder, const collection::PhotoCollection& photos,
                  const std::vector<ImageF>& radiance, const collection::CoherentResult& result) {
  for (std::size_t k = 0; k < photos.decomposed.size(); ++k) {
    io::IntrinsicLayers layers;
    layers.input = radiance[k];
    layers.albedo = result.albedo[k];
    layers.shading = result.illumination[k];
    const fs::path stem = folder / fs::path(photos.photos[photos.decomposed[k]].name).stem();
    io::write_layers(stem.string() + ".exr", layers);
    io::write_previews(stem, layers);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // lines appear as each result is known
  int exit_code = 0;
  std::optional<Args> parsed = parse_args(argc, argv, exit_code);
  if (!parsed) return exit_code;
  Args& args = *parsed;
  set_thread_count(std::stoi(args["--threads"]));
  const std::optional<DataSet> set = prepare_set(args);
  if (!set) return 2;

  collection::LoadOptions load;
  load.max_size = std::stoi(args["--max-size"]);
  load.encoding = args["--encoding"] == "srgb" ? ColorEncoding::kSrgb : ColorEncoding::kGamma22;
  for (const auto& v : set->truth_views) load.decompose.push_back(v + ".png");
  const collection::CoherentOptions options = collection_options(args);

  std::printf("load average before: %s\n", load_average().c_str());
  const Clock::time_point begin = Clock::now();
  const io::ColmapModel model = io::read_colmap_model(set->model_dir);
  if (args["--dense-truth"] != "0") {
    const fs::path dense = fs::temp_directory_path() / "intrinsic-bench-dense-truth";
    fs::create_directories(dense);
    load.dense_points = write_dense_truth(set->folder, model, std::stoi(args["--dense-truth"]), dense / "fused.ply");
  }
  collection::PhotoCollection photos = collection::load_photo_collection(model, set->folder / "images", load);
  if (options.illumination.grey_target == collection::GreyTarget::kShadingPrior)
    for (const int k : photos.decomposed)  // the sky, 0 in the truth, takes the luminance (grey_target)
      photos.photos[k].shading_prior = truth_layer(set->folder, model, photos.photos[k], "shading");
  const double load_seconds = seconds_since(begin);
  std::string stage_now;
  const collection::CoherentResult result = collection::decompose_collection(
      photos, options, [&](const std::string& stage, std::size_t done, std::size_t total) {
        if (stage == stage_now && done < total) return;
        stage_now = stage;
        std::fprintf(stderr, "[%7.1f s] %s %zu/%zu\n", seconds_since(begin), stage.c_str(), done, total);
      });
  const double end_to_end = seconds_since(begin);
  std::printf("load average after: %s\n", load_average().c_str());

  std::vector<ImageF> truth_albedo, truth_shading, masks, radiance;
  for (const int k : photos.decomposed) {
    const collection::CollectionPhoto& photo = photos.photos[k];
    truth_albedo.push_back(truth_layer(set->folder, model, photo, "albedo"));
    truth_shading.push_back(truth_layer(set->folder, model, photo, "shading"));
    masks.push_back(mask_of(truth_albedo.back()));
    radiance.push_back(photo.radiance);
  }

  std::vector<Method> methods;
  methods.push_back({"collection (this)", result.albedo, result.illumination, result.summary.total_seconds});
  if (args["--baselines"] == "1") add_baselines(radiance, methods);
  if (args["--stabilised-rows"] == "1") add_stabilised(radiance, result, methods);
  if (args["--reference-rows"] == "1") add_reference_rows(radiance, truth_shading, methods);

  // The long-range reflectance ratios that the pairs constrain, against the truth (LMSE, local,
  // does not see them).
  std::printf("\n| reliable pairs, |log ratio error| against the true albedo | median | 90th percentile | channel observations |\n");
  std::printf("|---|---|---|---|\n");
  print_pair_ratio_errors("estimated ratios (eq. 3)", pair_ratio_errors(photos, result.ratios, truth_albedo, {}));
  for (const Method& m : methods)
    print_pair_ratio_errors(m.name.c_str(), pair_ratio_errors(photos, result.ratios, truth_albedo, m.albedo));

  std::printf("\n%s: %zu photos decomposed at %dx%d, %zu photos for ratios, %d threads\n\n", args["--set"].c_str(),
              photos.decomposed.size(), photos.photos[photos.decomposed[0]].camera.width,
              photos.photos[photos.decomposed[0]].camera.height, photos.photos.size(), thread_count());
  print_scores(photos, methods, truth_albedo, truth_shading, masks, args["--per-photo"] == "1");
  print_stages(result.summary, load_seconds, end_to_end);

  if (args["--compare-solvers"] == "1") compare_solvers(photos, result, options);
  if (!args["--out"].empty()) write_layers(args["--out"], photos, radiance, result);
  if (set->temporary) fs::remove_all(*set->temporary);
  return 0;
}
