// intrinsic-image: decomposes one image, or every image of a folder, into albedo and shading
// layers (EXR, with sRGB PNG previews beside it).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/solver/baselines.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"
#include "intrinsic/solver/stroke_guided.hpp"
#include "intrinsic/strokes/flood_fill.hpp"
#include "intrinsic/strokes/rasterize.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;

namespace {

struct Settings {
  fs::path input, output, strokes, scribbles, mask, preview;
  std::string method = "meka";
  std::string encoding = "auto";
  bool previews = true;
  bool resume = false;
  solver::IntrinsicOptions options;
  solver::RetinexOptions retinex;
  strokes::FloodFillOptions fill;
};

// "auto" leaves the choice to io::read_rgb (sRGB for integer files).
std::optional<ColorEncoding> parse_encoding(const std::string& name) {
  if (name == "auto") return std::nullopt;
  return parse_color_encoding(name);
}

// Input | albedo | shading side by side, the shading scaled as io::write_previews scales it.
void write_strip(const fs::path& path, const io::IntrinsicLayers& layers) {
  const int w = layers.input.width(), h = layers.input.height();
  const ImageF shading = io::preview_shading(layers);
  ImageF strip(3 * w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        strip(x, y, c) = layers.input(x, y, c);
        strip(x + w, y, c) = layers.albedo(x, y, c);
        strip(x + 2 * w, y, c) = shading(x, y, shading.channels() == 3 ? c : 0);
      }
  io::write_png(path, strip, ColorEncoding::kSrgb, 8, io::kPreviewCompression);
}

// A scribble mask marks pixels of the image: one of another size would put strokes elsewhere.
void check_scribbles_size(const fs::path& scribbles, const fs::path& input, const ImageF& image) {
  const io::ImageInfo info = io::read_image_info(scribbles);
  if (info.width != image.width() || info.height != image.height())
    throw InvalidArgument(scribbles.string() + ": the scribble mask is " + std::to_string(info.width) + "x" +
                          std::to_string(info.height) + ", the image " + input.string() + " is " +
                          std::to_string(image.width()) + "x" + std::to_string(image.height()));
}

// The folders of every output, made before the solve: one that cannot be made fails the image
// before anything is written.
void make_output_folders(const fs::path& output, const Settings& settings) {
  for (const fs::path& file : {output, settings.preview}) {
    if (file.empty() || !file.has_parent_path()) continue;
    std::error_code error;
    fs::create_directories(file.parent_path(), error);
    if (error) throw IoError(file.parent_path().string() + ": cannot create folder: " + error.message());
  }
}

// The three PNG previews io::write_previews writes beside an output EXR.
std::vector<fs::path> preview_files(const fs::path& exr) {
  const std::string stem = fs::path(exr).replace_extension().string();
  return {stem + ".input.png", stem + ".albedo.png", stem + ".shading.png"};
}

// Writes the strip, the previews and then the EXR: --resume takes the EXR as the mark of a
// complete output, so it comes last. A failed write removes the files this call created before
// it, so a failed image leaves no output of its own.
void write_outputs(const fs::path& output, const io::IntrinsicLayers& layers, const Settings& settings) {
  std::vector<fs::path> created;
  const auto about_to_write = [&](const std::vector<fs::path>& files) {
    for (const fs::path& file : files)
      if (!fs::exists(file)) created.push_back(file);
  };
  try {
    if (!settings.preview.empty()) {
      about_to_write({settings.preview});
      write_strip(settings.preview, layers);
    }
    if (settings.previews) {
      about_to_write(preview_files(output));
      io::write_previews(fs::path(output).replace_extension(), layers);
    }
    about_to_write({output});
    io::write_layers(output, layers);
  } catch (...) {
    std::error_code ignored;
    for (const fs::path& file : created) fs::remove(file, ignored);
    throw;
  }
}

// One image, read and checked, with its mask and strokes: what the solve needs.
struct LoadedImage {
  fs::path input;
  solver::IntrinsicProblem problem;
  std::vector<io::Stroke> strokes;
};

// Reads `input` (and the single-image options' files) and makes the folders of its outputs.
LoadedImage load_image(const fs::path& input, const fs::path& output, const Settings& settings) {
  LoadedImage loaded{input, {}, {}};
  solver::IntrinsicProblem& problem = loaded.problem;
  problem.image = io::read_rgb(input, parse_encoding(settings.encoding));
  if (const std::int64_t blackened = io::blacken_non_finite(problem.image))
    std::cerr << "warning: " << input.string() << ": " << blackened
              << " pixels with a NaN or infinite channel, read as black\n";
  make_output_folders(output, settings);
  if (!settings.mask.empty()) {
    problem.mask = io::read_mask(settings.mask);
    if (!problem.mask.same_size(problem.image))
      throw InvalidArgument(settings.mask.string() + ": mask size differs from " + input.string());
  }
  if (!settings.strokes.empty() || !settings.scribbles.empty()) {
    if (!settings.scribbles.empty()) check_scribbles_size(settings.scribbles, input, problem.image);
    loaded.strokes = settings.strokes.empty() ? io::read_scribbles(settings.scribbles) : io::read_strokes(settings.strokes);
    problem.strokes = strokes::rasterize(loaded.strokes, problem.width(), problem.height());
  }
  return loaded;
}

// The layers of one image, a one-line summary of its solve and the solve's wall time.
struct DecomposedImage {
  io::IntrinsicLayers layers;
  std::string brief;
  double solve_seconds = 0.0;
};

DecomposedImage decompose(LoadedImage loaded, const Settings& settings, solver::IntrinsicSolver& meka_solver) {
  solver::IntrinsicProblem& problem = loaded.problem;
  const auto solve_start = std::chrono::steady_clock::now();
  solver::IntrinsicResult result;
  std::string meka_brief;
  if (settings.method == "meka" && !loaded.strokes.empty()) {
    // Strokes with `fill` grow over a first decomposition's albedo, then the image is solved again.
    solver::StrokeGuidedResult guided =
        solver::decompose_with_strokes(meka_solver, problem, loaded.strokes, settings.fill);
    meka_brief = guided.brief();
    result = std::move(guided.result);
    problem.strokes = std::move(guided.strokes);
  } else if (settings.method == "meka") {
    result = meka_solver.solve(problem);
    meka_brief = result.summary.brief();
  } else if (settings.method == "retinex") {
    result = solver::color_retinex(problem, settings.retinex);
  } else {
    result = solver::constant_shading(problem);
  }

  DecomposedImage out;
  out.solve_seconds = seconds_since(solve_start);
  io::IntrinsicLayers& layers = out.layers;
  layers.input = std::move(problem.image);
  layers.albedo = std::move(result.albedo);
  layers.shading = std::move(result.shading);
  layers.mask = std::move(problem.mask);
  if (!problem.strokes.empty()) layers.stroke_id = problem.strokes.id;
  layers.metadata["method"] = settings.method;
  layers.metadata["source"] = loaded.input.filename().string();
  layers.metadata["options"] = settings.method == "meka" ? settings.options.to_string()
                               : settings.method == "retinex"
                                   ? "threshold_gray=" + std::to_string(settings.retinex.threshold_gray) +
                                         " threshold_color=" + std::to_string(settings.retinex.threshold_color)
                                   : "";
  const bool recoloured =
      settings.method == "meka" &&
      std::any_of(problem.strokes.constraints.begin(), problem.strokes.constraints.end(),
                  [](const strokes::StrokeConstraint& c) { return c.type == io::StrokeType::kRecolor; });
  layers.metadata["normalisation"] =
      settings.method == "constant" ? "albedo scaled so that the largest channel of its brightest pixel is 1"
      : recoloured                  ? "none: the recolour strokes fix the albedo's scale"
                                    : "albedo scaled so that its 99th percentile of max(R,G,B) is 1";
  if (settings.method == "meka") {
    out.brief = meka_brief;
  } else {
    char text[64];
    std::snprintf(text, sizeof text, "%s, %.1f ms", settings.method.c_str(), 1000.0 * result.summary.total_seconds);
    out.brief = text;
  }
  return out;
}

// Whether an earlier run wrote this output in full: the EXR and, when previews are on, the three
// PNGs written before it. Every file is renamed into place once written, so one that exists is
// whole.
bool output_complete(const fs::path& exr, const Settings& settings) {
  if (!fs::exists(exr)) return false;
  if (!settings.previews) return true;
  const std::vector<fs::path> previews = preview_files(exr);
  return std::all_of(previews.begin(), previews.end(), [](const fs::path& file) { return fs::exists(file); });
}

// Where a folder run writes the layers of `input`.
fs::path output_of(const Settings& settings, const fs::path& input) {
  return settings.output / (input.stem().string() + ".exr");
}

// What a folder run ends with: the failed images' messages, in name order, and the solves' time.
struct FolderRun {
  std::vector<std::string> failures;
  double solve_seconds = 0.0;
};

// Decomposes `inputs` in turn. The next image is read, and the last one's outputs are written,
// on threads of their own while the solver works: a folder run is bound by the solve, not by
// the files. `progress` advances once an image is written or has failed.
FolderRun decompose_in_turn(const std::vector<fs::path>& inputs, const Settings& settings,
                            solver::IntrinsicSolver& meka_solver, tools::Progress& progress) {
  FolderRun run;
  const auto read = [&](const fs::path& input) {
    return std::async(std::launch::async, [&settings, input, output = output_of(settings, input)] {
      return load_image(input, output, settings);
    });
  };
  std::future<void> writing;
  const auto written = [&] {
    if (!writing.valid()) return;
    try {
      writing.get();
    } catch (const std::exception& e) {
      run.failures.push_back(e.what());
    }
    progress.advance();
  };
  std::future<LoadedImage> reading;
  if (!inputs.empty()) reading = read(inputs.front());
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    std::optional<DecomposedImage> image;
    std::string failure;
    try {
      LoadedImage loaded = reading.get();
      if (k + 1 < inputs.size()) reading = read(inputs[k + 1]);
      image = decompose(std::move(loaded), settings, meka_solver);
      run.solve_seconds += image->solve_seconds;
    } catch (const std::exception& e) {
      if (k + 1 < inputs.size() && !reading.valid()) reading = read(inputs[k + 1]);
      failure = e.what();
    }
    written();  // the image before, so that failures stay in name order
    if (!image) {
      run.failures.push_back(failure);
      progress.advance();
      continue;
    }
    const fs::path output = output_of(settings, inputs[k]);
    writing = std::async(std::launch::async, [&settings, output, image = std::move(*image)] {
      write_outputs(output, image.layers, settings);
    });
  }
  written();
  return run;
}

int run(const Settings& settings) {
  // One solver for every image: same-sized images reuse its workspace.
  solver::IntrinsicSolver meka_solver(settings.options);
  if (!fs::exists(settings.input)) throw IoError(settings.input.string() + ": no such file or folder");
  if (!fs::is_directory(settings.input)) {
    if (fs::is_directory(settings.output))
      throw InvalidArgument(settings.output.string() + ": is a folder; give the output EXR's path");
    DecomposedImage image = decompose(load_image(settings.input, settings.output, settings), settings, meka_solver);
    write_outputs(settings.output, image.layers, settings);
    std::cout << settings.input.filename().string() << ": " << image.brief << "\n";
    return 0;
  }

  if (!settings.strokes.empty() || !settings.scribbles.empty() || !settings.mask.empty() || !settings.preview.empty())
    throw InvalidArgument("--strokes, --scribbles, --mask and --preview apply to a single input image, not a folder");
  std::vector<fs::path> inputs;
  for (const auto& entry : fs::directory_iterator(settings.input))
    if (entry.is_regular_file() && io::is_image_file(entry.path())) inputs.push_back(entry.path());
  std::sort(inputs.begin(), inputs.end());
  if (inputs.empty()) throw IoError(settings.input.string() + ": no images (PNG, JPEG, EXR, TIFF) in this folder");
  fs::create_directories(settings.output);

  const auto start = std::chrono::steady_clock::now();
  std::vector<fs::path> todo;
  std::size_t complete = 0;
  for (const fs::path& input : inputs) {
    if (settings.resume && output_complete(output_of(settings, input), settings)) ++complete;
    else todo.push_back(input);
  }
  tools::Progress progress("decomposing", inputs.size(), "images");
  progress.advance(complete);
  const FolderRun folder = decompose_in_turn(todo, settings, meka_solver, progress);
  progress.finish();
  const std::vector<std::string>& failures = folder.failures;
  for (const std::string& failure : failures) std::cerr << "error: " << failure << "\n";
  std::cout << inputs.size() - failures.size() - complete << " of " << inputs.size() << " images decomposed into "
            << settings.output.string();
  if (settings.resume) std::cout << ", " << complete << " already complete";
  // How close the run came to the solve alone: the rest is reading and writing not hidden.
  char timing[96];
  std::snprintf(timing, sizeof timing, " in %.1f s (solving %.1f s)", seconds_since(start), folder.solve_seconds);
  std::cout << timing;
  std::cout << "\n";
  return failures.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  CLI::App app{
      "Decompose an image into albedo (reflectance) and grey shading, image = albedo x shading.\n"
      "Writes an EXR with layers R,G,B (input, linear), albedo.*, shading.* (and stroke.id, mask.Y\n"
      "when given) plus sRGB previews <out>.albedo.png, <out>.shading.png, <out>.input.png.\n"
      "With a folder as INPUT, every image in it is decomposed into OUT/<stem>.exr.",
      "intrinsic-image"};
  app.add_option("input", s.input, "Input image (PNG 8/16-bit, JPEG, TIFF: sRGB; EXR: linear) or a folder")
      ->required();
  app.add_option("-o,--output", s.output, "Output EXR (or folder, when INPUT is a folder)")->required();
  auto* strokes = app.add_option("--strokes", s.strokes, "User strokes, JSON (docs/strokes.md)")->check(CLI::ExistingFile);
  app.add_option("--scribbles", s.scribbles, "User strokes as a scribble mask PNG (docs/strokes.md)")
      ->check(CLI::ExistingFile)
      ->excludes(strokes);
  app.add_option("--mask", s.mask, "Solve only where this image is non-zero")->check(CLI::ExistingFile);
  app.add_option("--preview", s.preview, "Also write input | albedo | shading side by side to this PNG");
  app.add_flag("!--no-previews", s.previews, "Do not write the PNG previews beside the EXR");
  app.add_flag("--resume", s.resume,
               "With a folder: skip the images whose outputs an earlier run wrote in full (the EXR and, unless "
               "--no-previews, its previews), so that a stopped run goes on where it was");
  app.add_option("--method", s.method, "meka (the solver), retinex (Color Retinex baseline), constant (albedo = image)")
      ->check(CLI::IsMember({"meka", "retinex", "constant"}))
      ->capture_default_str();
  app.add_option("--input-encoding", s.encoding, "How integer inputs map to linear: auto (sRGB), srgb, linear, gamma2.2")
      ->check(CLI::IsMember({"auto", "srgb", "linear", "gamma2.2"}))
      ->capture_default_str();
  auto& o = s.options;
  app.add_option("--levels", o.levels, "Coarse-to-fine pyramid levels")->capture_default_str();
  app.add_option("--irls", o.irls_iterations, "IRLS iterations per level")->capture_default_str();
  app.add_option("--pcg", o.pcg_iterations, "PCG iterations per IRLS iteration")->capture_default_str();
  app.add_option("--tile", o.tile_size, "Side of the solver's sub-domains (pixels)")->capture_default_str();
  app.add_option("--p", o.p, "Reflectance sparsity norm p (eq. 6)")->capture_default_str();
  app.add_option("--w-sparsity", o.w_sparsity, "Weight of reflectance sparsity")->capture_default_str();
  app.add_option("--w-global", o.w_global, "Weight of the long-range chroma prior")->capture_default_str();
  app.add_option("--w-shading", o.w_shading, "Weight of shading smoothness")->capture_default_str();
  app.add_option("--w-chroma", o.w_chroma, "Weight of reflectance chroma")->capture_default_str();
  app.add_option("--w-user", o.w_user, "Weight of user strokes (eq. 7)")->capture_default_str();
  app.add_option("--fill-epsilon", s.fill.epsilon,
                 "Strokes with \"fill\": true grow over pixels whose albedo (of a first decomposition) lies within "
                 "this linear-RGB distance of the stroke's mean")
      ->capture_default_str();
  app.add_option("--retinex-gray", s.retinex.threshold_gray, "Color Retinex grey-gradient threshold")->capture_default_str();
  app.add_option("--retinex-color", s.retinex.threshold_color, "Color Retinex chroma-gradient threshold")
      ->capture_default_str();
  tools::add_threads_option(app);
  return tools::run_tool(app, argc, argv, [&] {
    s.options.validate();
    s.retinex.validate();
    s.fill.validate();
    return run(s);
  });
}
