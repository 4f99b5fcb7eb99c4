// intrinsic-eval: scores a decomposition (a layers EXR) against ground truth, or the temporal
// stability of a decomposed RGB-D sequence, and prints one JSON object with every metric to stdout.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/tool_main.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/eval/decomposition_errors.hpp"
#include "intrinsic/eval/temporal_stability.hpp"
#include "intrinsic/eval/whdr.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"

namespace {

using namespace intrinsic;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

std::string size_of(const ImageF& image) {
  return std::to_string(image.width()) + "x" + std::to_string(image.height());
}

// A ground-truth layer: colour channels only (an alpha channel is dropped), the size of the
// prediction.
ImageF read_truth(const char* flag, const fs::path& path, std::optional<ColorEncoding> encoding,
                  const ImageF& prediction, const fs::path& prediction_path) {
  ImageF image = io::read_image(path, encoding);
  if (image.channels() == 2 || image.channels() == 4) {
    // Grey + alpha or RGB + alpha.
    ImageF colour(image.width(), image.height(), image.channels() - 1);
    for (std::size_t i = 0; i < image.pixel_count(); ++i)
      for (int c = 0; c < colour.channels(); ++c)
        colour.data()[i * colour.channels() + c] = image.data()[i * image.channels() + c];
    image = std::move(colour);
  }
  if (image.channels() != 1 && image.channels() != 3)
    throw InvalidArgument(std::string(flag) + " " + path.string() + " has " + std::to_string(image.channels()) +
                          " channels; expected 1 (grey) or 3 (RGB)");
  if (!image.same_size(prediction))
    throw InvalidArgument("size mismatch: " + std::string(flag) + " " + path.string() + " is " + size_of(image) +
                          " but --pred " + prediction_path.string() + " is " + size_of(prediction));
  return image;
}

// 1 where any colour channel of the file is non-zero, else 0.
ImageF read_mask(const fs::path& path, const ImageF& prediction, const fs::path& prediction_path) {
  const ImageU16 raw = io::read_image_u16(path);
  if (!raw.same_size(prediction))
    throw InvalidArgument("size mismatch: --mask " + path.string() + " is " + std::to_string(raw.width()) + "x" +
                          std::to_string(raw.height()) + " but --pred " + prediction_path.string() + " is " +
                          size_of(prediction));
  const int colour_channels = raw.channels() == 2 || raw.channels() == 4 ? raw.channels() - 1 : raw.channels();
  ImageF mask(raw.width(), raw.height(), 1, 0.0f);
  for (std::size_t i = 0; i < raw.pixel_count(); ++i)
    for (int c = 0; c < colour_channels; ++c)
      if (raw.data()[i * raw.channels() + c] != 0) mask.data()[i] = 1.0f;
  return mask;
}

json optional_number(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

int run_image(const fs::path& pred, const fs::path& albedo_path, const fs::path& shading_path,
              const std::optional<fs::path>& mask_path, std::optional<ColorEncoding> encoding, bool brief) {
  const io::IntrinsicLayers layers = io::read_layers(pred);
  const ImageF truth_albedo = read_truth("--albedo", albedo_path, encoding, layers.albedo, pred);
  const ImageF truth_shading = read_truth("--shading", shading_path, encoding, layers.albedo, pred);
  const ImageF mask = mask_path ? read_mask(*mask_path, layers.albedo, pred) : ImageF();
  const eval::DecompositionErrors e = [&] {
    try {
      return eval::evaluate_decomposition(truth_albedo, truth_shading, layers.albedo, layers.shading, mask);
    } catch (const InvalidArgument& error) {  // e.g. an image smaller than one LMSE window
      throw InvalidArgument("--pred " + pred.string() + ": " + error.what());
    }
  }();
  if (brief) {
    std::cout << e.brief() << "\n";
    return 0;
  }
  const json out = {
      {"prediction", pred.string()},
      {"width", layers.albedo.width()},
      {"height", layers.albedo.height()},
      {"evaluated_pixels", e.evaluated_pixels},
      {"albedo",
       {{"mse", e.albedo_mse},
        {"si_mse", e.albedo_si_mse},
        {"lmse", e.lmse.albedo_lmse},
        {"lmse_per_channel", e.lmse.albedo_lmse_per_channel}}},
      {"shading",
       {{"mse", e.shading_mse},
        {"si_mse", e.shading_si_mse},
        {"lmse", e.lmse.shading_lmse},
        {"lmse_per_channel", e.lmse.shading_lmse_per_channel}}},
      {"mit_lmse", e.lmse.lmse},
      {"mit_lmse_per_channel", e.lmse.lmse_per_channel},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

int run_whdr(const fs::path& pred, const fs::path& judgements_path, double delta) {
  const io::IntrinsicLayers layers = io::read_layers(pred);
  const eval::Judgements judgements = eval::read_judgements(judgements_path);
  const eval::WhdrResult r = eval::whdr(layers.albedo, judgements, {.delta = delta});
  const json out = {
      {"prediction", pred.string()},
      {"judgements", judgements_path.string()},
      {"delta", delta},
      {"whdr", optional_number(r.whdr)},
      {"whdr_equal", optional_number(r.whdr_equal)},
      {"whdr_inequal", optional_number(r.whdr_inequal)},
      {"comparisons_counted", r.comparisons_counted},
      {"comparisons_skipped", r.comparisons_skipped},
      {"weight_sum", r.weight_sum},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

// ---- temporal ---------------------------------------------------------------------------------

// A frame's time stamp as TUM files print it.
std::string format_time(double seconds) {
  char text[64];
  std::snprintf(text, sizeof text, "%.6f", seconds);
  return text;
}

// "A:B" (B excluded), "A:" (to the end) or ":B", clamped to the sequence's length.
std::pair<std::size_t, std::size_t> frame_range(const std::string& text, std::size_t size) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw InvalidArgument("--frames: expected A:B (B excluded), got '" + text + "'");
  auto index = [&](const std::string& part, std::size_t fallback) {
    if (part.empty()) return fallback;
    if (part.find_first_not_of("0123456789") != std::string::npos || part.size() > 18)
      throw InvalidArgument("--frames: '" + part + "' is not a frame index");
    return static_cast<std::size_t>(std::stoull(part));
  };
  const std::size_t first = index(text.substr(0, colon), 0);
  const std::size_t last = std::min(size, index(text.substr(colon + 1), size));
  if (first >= last)
    throw InvalidArgument("--frames " + text + " selects none of the " + std::to_string(size) +
                          " frames of the sequence");
  return {first, last};
}

// The camera-to-world pose of every frame of `sequence`: from a TUM trajectory file, matched by
// time stamp (exactly or within kTrajectoryTimeTolerance), or else the sequence's ground truth.
constexpr double kTrajectoryTimeTolerance = 1e-4;  // seconds

std::vector<Rigid3f> frame_poses(const io::RgbdSequence& sequence, const std::optional<fs::path>& trajectory_path) {
  std::vector<Rigid3f> poses;
  poses.reserve(sequence.size());
  if (!trajectory_path) {
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const io::RgbdFrameInfo& info = sequence.frames()[i];
      if (!info.world_from_camera)
        throw InvalidArgument("frame " + info.name + " (timestamp " + format_time(info.timestamp) + ") of --sequence " +
                              sequence.folder().string() +
                              " has no ground-truth pose; give the decomposition's poses with --trajectory");
      poses.push_back(info.world_from_camera->cast<float>());
    }
    return poses;
  }
  std::vector<TumPose> trajectory = io::read_tum_trajectory(*trajectory_path);
  if (trajectory.empty()) throw InvalidArgument("--trajectory " + trajectory_path->string() + " holds no pose");
  std::stable_sort(trajectory.begin(), trajectory.end(),
                   [](const TumPose& a, const TumPose& b) { return a.timestamp < b.timestamp; });
  for (const io::RgbdFrameInfo& info : sequence.frames()) {
    const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), info.timestamp,
                                        [](const TumPose& pose, double t) { return pose.timestamp < t; });
    auto nearest = after;
    if (after == trajectory.end() ||
        (after != trajectory.begin() && info.timestamp - (after - 1)->timestamp < after->timestamp - info.timestamp))
      nearest = after - 1;
    const double gap = std::abs(nearest->timestamp - info.timestamp);
    if (!(gap <= kTrajectoryTimeTolerance))
      throw InvalidArgument("--trajectory " + trajectory_path->string() + " has no pose for frame " + info.name +
                            " (timestamp " + format_time(info.timestamp) + "; the nearest is at " +
                            format_time(nearest->timestamp) + ", more than 1e-4 s away)");
    poses.push_back(to_rigid(*nearest).cast<float>());
  }
  return poses;
}

json statistics_json(const eval::ErrorStatistics& e) {
  return {{"count", e.count},   {"mean", e.mean}, {"median", e.median},
          {"rms", e.rms},       {"max", e.max},   {"fraction_within", e.fraction_within}};
}

struct TemporalSettings {
  fs::path pred;
  fs::path sequence;
  std::optional<fs::path> trajectory;
  std::string frames = ":";
  eval::TemporalStabilityOptions options;
  bool brief = false;
};

int run_temporal(const TemporalSettings& settings) {
  settings.options.validate();
  if (!fs::is_directory(settings.sequence))
    throw InvalidArgument("--sequence " + settings.sequence.string() +
                          (fs::exists(settings.sequence) ? " is not a folder" : ": no such folder"));
  if (!fs::is_directory(settings.pred))
    throw InvalidArgument("--pred " + settings.pred.string() +
                          (fs::exists(settings.pred) ? " is not a folder" : ": no such folder"));
  if (settings.trajectory && !fs::is_regular_file(*settings.trajectory))
    throw InvalidArgument("--trajectory " + settings.trajectory->string() + ": no such file");

  io::RgbdSequence sequence = io::RgbdSequence::open(settings.sequence);
  const auto [first, last] = frame_range(settings.frames, sequence.size());
  sequence.restrict_to(first, last);
  const PinholeCamera& camera = sequence.camera();
  const std::string camera_size = std::to_string(camera.width) + "x" + std::to_string(camera.height);

  // Every frame's layers file must be there before anything is read.
  std::vector<fs::path> layer_paths;
  std::size_t missing = 0;
  std::string first_missing;
  for (const io::RgbdFrameInfo& info : sequence.frames()) {
    layer_paths.push_back(settings.pred / (info.name + ".exr"));
    if (!fs::is_regular_file(layer_paths.back()) && missing++ == 0)
      first_missing = layer_paths.back().string() + " (frame " + std::to_string(first + layer_paths.size() - 1) + ")";
  }
  if (missing > 0)
    throw InvalidArgument("missing prediction " + first_missing +
                          (missing > 1 ? " and " + std::to_string(missing - 1) + " more" : std::string()) +
                          ": --pred must hold <frame name>.exr for every evaluated frame (see --frames)");

  const std::vector<Rigid3f> poses = frame_poses(sequence, settings.trajectory);

  std::vector<eval::SequenceFrame> frames(sequence.size());
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const io::RgbdFrameInfo& info = sequence.frames()[i];
    eval::SequenceFrame& frame = frames[i];
    frame.albedo = io::read_layers(layer_paths[i]).albedo;
    if (!frame.albedo.same_size(camera.width, camera.height))
      throw InvalidArgument("size mismatch: --pred " + layer_paths[i].string() + " is " + size_of(frame.albedo) +
                            " but the sequence's camera is " + camera_size);
    frame.depth = io::read_depth(info.depth_path, sequence.depth_scale());
    if (!frame.depth.same_size(camera.width, camera.height))
      throw InvalidArgument("size mismatch: depth " + info.depth_path.string() + " is " + size_of(frame.depth) +
                            " but the sequence's camera is " + camera_size);
    frame.world_from_camera = poses[i];
  }

  const eval::TemporalStability s = eval::temporal_stability(frames, camera, settings.options);
  if (settings.brief) {
    std::cout << s.brief() << "\n";
    return 0;
  }
  json per_frame = json::array();
  for (std::size_t i = 0; i < sequence.size(); ++i)
    per_frame.push_back({{"index", first + i},
                         {"name", sequence.frames()[i].name},
                         {"log_offset", i < s.frame_log_offsets.size() ? s.frame_log_offsets[i] : 0.0}});
  const json out = {
      {"prediction", settings.pred.string()},
      {"sequence", settings.sequence.string()},
      {"layout", io::to_string(sequence.layout())},
      {"poses", settings.trajectory ? settings.trajectory->string() : std::string("ground truth")},
      {"width", camera.width},
      {"height", camera.height},
      {"first_frame", first},
      {"frames", sequence.size()},
      {"max_frame_gap", settings.options.max_frame_gap},
      {"stride", settings.options.pixel_stride},
      {"tolerance", settings.options.tolerance},
      {"max_depth_difference", settings.options.max_relative_depth_difference},
      {"raw", statistics_json(s.raw)},
      {"scale_aligned", statistics_json(s.scale_aligned)},
      {"pairs", s.pairs},
      {"candidates", s.candidates},
      {"outside", s.outside},
      {"occluded", s.occluded},
      {"per_frame", per_frame},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Scores an intrinsic decomposition and prints one JSON object with every metric to stdout.\n"
      "The prediction is a layers EXR as the intrinsic-* tools write it (albedo.R/G/B, shading.R/G/B),\n"
      "for `temporal` a folder of them, one per frame of an RGB-D sequence.",
      "intrinsic-eval"};
  app.require_subcommand(1);
  intrinsic::tools::add_threads_option(app);
  app.fallthrough();

  fs::path pred, albedo, shading, judgements;
  std::optional<fs::path> mask;
  std::string gt_encoding = "auto";
  bool brief = false;
  double delta = 0.10;

  app.footer(
      "Examples:\n"
      "  intrinsic-eval image --pred out.exr --albedo gt_albedo.exr --shading gt_shading.exr --mask mask.png\n"
      "  intrinsic-eval whdr --pred out.exr --judgements 12345.json\n"
      "  intrinsic-eval temporal --pred OUT/frames --sequence SEQ --trajectory OUT/trajectory.txt");

  CLI::App* image = app.add_subcommand("image", "Score albedo and shading against ground-truth images");
  image->footer(
      "Prints: albedo and shading {mse, si_mse, lmse, lmse_per_channel}, mit_lmse, mit_lmse_per_channel,\n"
      "evaluated_pixels. si_mse fits one least-squares scale per channel; LMSE is Grosse et al. 2009\n"
      "(20 px windows, shift 10, one scale per window, normalised by the truth's energy) on the grey\n"
      "(channel mean) images, and per channel; mit_lmse = 0.5 LMSE(albedo) + 0.5 LMSE(shading).\n"
      "Grey ground-truth shading is compared against each channel of the prediction. The prediction's\n"
      "own mask.Y layer is not used.");
  image->add_option("--pred", pred, "The decomposition, a layers EXR")->required()->check(CLI::ExistingFile);
  image->add_option("--albedo", albedo, "Ground-truth albedo image (EXR: linear; PNG: see --gt-encoding)")
      ->required()
      ->check(CLI::ExistingFile);
  image->add_option("--shading", shading, "Ground-truth shading image, grey or RGB")->required()->check(CLI::ExistingFile);
  image->add_option("--mask", mask, "Evaluate only where this PNG is non-zero (default: every pixel)")
      ->check(CLI::ExistingFile);
  image->add_option("--gt-encoding", gt_encoding,
                    "How ground-truth pixel values map to linear: auto (EXR/float linear, PNG/JPEG sRGB), linear, "
                    "srgb. The MIT intrinsic images PNGs are linear.")
      ->check(CLI::IsMember({"auto", "linear", "srgb"}))
      ->capture_default_str();
  image->add_flag("--brief", brief, "Print one line of text instead of JSON");

  CLI::App* whdr = app.add_subcommand("whdr", "Score the albedo against an Intrinsic Images in the Wild judgement file");
  whdr->footer(
      "Prints: whdr (Bell et al. 2014), whdr_equal and whdr_inequal (over the comparisons humans judged\n"
      "equal, or one darker), comparisons_counted, comparisons_skipped, weight_sum. A score is null when\n"
      "no comparison counts (judgements need a darker answer, a positive weight and opaque points).");
  whdr->add_option("--pred", pred, "The decomposition, a layers EXR")->required()->check(CLI::ExistingFile);
  whdr->add_option("--judgements", judgements, "The photo's judgement JSON file")->required()->check(CLI::ExistingFile);
  whdr->add_option("--delta", delta, "Ratio threshold between 'equal' and 'darker'")
      ->capture_default_str()
      ->check(tools::kNonNegativeNumber);

  TemporalSettings t;
  CLI::App* temporal = app.add_subcommand(
      "temporal", "Score the temporal stability of the albedo of a decomposed RGB-D sequence");
  temporal->footer(
      "Measures how much the predicted albedo of one surface point changes between the frames that\n"
      "see it (eval/temporal_stability.hpp): every pixel with valid depth of frame i is reprojected\n"
      "into frame j (0 < j - i <= --max-frame-gap) with the depth and the camera poses; points\n"
      "outside frame j, or whose depth disagrees with frame j's (occluded), are left out; for the\n"
      "others the error is the mean over channels of |log albedo_i - log albedo_j| (bilinear in\n"
      "the log domain). `raw` summarises these as they are; `scale_aligned` after one least-squares\n"
      "log offset per frame (albedo is only defined up to scale: this measures flicker of the\n"
      "pattern alone). Report raw for a method that claims a fixed scale.\n"
      "Inputs: --sequence gives depth and camera (TUM, 7-Scenes or plain folders); --pred holds one\n"
      "layers EXR per evaluated frame, named <colour file stem>.exr (as intrinsic-rgbd writes\n"
      "OUT/frames); poses come from --trajectory (TUM lines, matched to the frames' time stamps\n"
      "within 1e-4 s), else the sequence's ground truth. The layers' mask.Y is not used.\n"
      "Prints: raw and scale_aligned {count, mean, median, rms, max, fraction_within (<= --tolerance)},\n"
      "pairs, candidates (source pixels with valid depth), outside, occluded (raw.count + outside +\n"
      "occluded = candidates), frames, and per_frame {index, name, log_offset}. All frames are held in\n"
      "memory at once (albedo and depth: 16 bytes a pixel).");
  temporal->add_option("--pred", t.pred, "Folder of layers EXRs, <frame name>.exr")->required();
  temporal->add_option("--sequence", t.sequence, "The RGB-D sequence folder (depth, camera, ground-truth poses)")
      ->required();
  temporal->add_option("--trajectory", t.trajectory,
                       "Camera-to-world poses, a TUM trajectory file (default: the sequence's ground truth)");
  temporal->add_option("--frames", t.frames, "Evaluate sequence frames A:B (B excluded; either may be left out)")
      ->capture_default_str();
  temporal->add_option("--max-frame-gap", t.options.max_frame_gap, "Compare frames up to this many apart (1: consecutive)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  temporal->add_option("--stride", t.options.pixel_stride, "Use every n-th pixel in x and y of each source frame")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 16));
  temporal->add_option("--tolerance", t.options.tolerance,
                       "Errors up to this count as stable for fraction_within (log units; 0.1 ~ a 10.5 % ratio)")
      ->capture_default_str()
      ->check(tools::kNonNegativeNumber);
  temporal->add_option("--max-depth-difference", t.options.max_relative_depth_difference,
                       "Occlusion test: largest |depth_j - z| relative to z")
      ->capture_default_str()
      ->check(tools::kPositiveNumber);
  temporal->add_flag("--brief", t.brief, "Print one line of text instead of JSON");

  return intrinsic::tools::run_tool(app, argc, argv, [&] {
    const int status = [&] {
      if (temporal->parsed()) return run_temporal(t);
      if (image->parsed()) {
        const std::optional<ColorEncoding> encoding =
            gt_encoding == "auto" ? std::nullopt : std::optional(parse_color_encoding(gt_encoding));
        return run_image(pred, albedo, shading, mask, encoding, brief);
      }
      return run_whdr(pred, judgements, delta);
    }();
    // The scores are the output: on a full disk the run must not pass for one that printed them.
    errno = 0;
    std::cout.flush();
    if (!std::cout)
      throw IoError(std::string("stdout: cannot write the scores") +
                    (errno != 0 ? std::string(": ") + std::strerror(errno) : ""));
    return status;
  });
}
