// intrinsic-rgbd: scene-level intrinsic video of a static RGB-D sequence (Meka et al. 2017). Two
// passes over the frames: the first tracks, reconstructs and fuses reflectance; then the user's
// strokes are placed on the model and the second pass decomposes every frame with strokes and
// stabilisation, writing the layers, the albedo-coloured mesh, the trajectory and a report.
// With --reconstruct-only it tracks and fuses geometry alone.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/output_folder.hpp"
#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/statistics.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/ply.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/tracking/reconstruction.hpp"
#include "intrinsic/video/intrinsic_video.hpp"
#include "intrinsic/video/offline.hpp"
#include "intrinsic/video/video_summary.hpp"
#include "intrinsic/volume/mesh.hpp"

namespace {

using namespace intrinsic;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

PinholeCamera parse_intrinsics(const std::string& text) {
  std::vector<float> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InvalidArgument("--intrinsics: '" + item + "' is not a number (expected fx,fy,cx,cy)");
    }
  }
  if (values.size() != 4) throw InvalidArgument("--intrinsics: expected 4 numbers fx,fy,cx,cy, got '" + text + "'");
  PinholeCamera camera;  // width and height 0: the size of the images
  camera.fx = values[0];
  camera.fy = values[1];
  camera.cx = values[2];
  camera.cy = values[3];
  return camera;
}

// "A:B" (B excluded), "A:" (to the end) or ":B".
std::pair<std::size_t, std::size_t> parse_frames(const std::string& text, std::size_t size) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw InvalidArgument("--frames: expected A:B, got '" + text + "'");
  auto number = [&](const std::string& part, std::size_t fallback) -> std::size_t {
    if (part.empty()) return fallback;
    if (part.find_first_not_of("0123456789") != std::string::npos)
      throw InvalidArgument("--frames: '" + part + "' is not a frame index");
    return static_cast<std::size_t>(std::stoull(part));
  };
  const std::size_t first = number(text.substr(0, colon), 0);
  const std::size_t last = std::min(size, number(text.substr(colon + 1), size));
  if (first >= last)
    throw InvalidArgument("--frames " + text + " selects no frame of the " + std::to_string(size) + " in the sequence");
  return {first, last};
}

struct Settings {
  fs::path sequence;
  fs::path output;
  bool reconstruct_only = false;
  std::string poses = "track";
  float voxel_size = 0.01f;
  std::optional<float> truncation;
  std::optional<double> depth_scale;
  float depth_min = 0.1f;
  float depth_max = 4.0f;
  std::optional<std::string> intrinsics;
  std::optional<std::string> frames;
  std::int64_t max_blocks = volume::VolumeOptions{}.max_blocks;
  std::optional<double> max_memory_mb;
  // The intrinsic video.
  fs::path strokes;
  bool no_strokes = false;
  bool no_fusion = false;
  bool previews = true;
  std::string on_bad_frame = "skip";
  video::VideoOptions video;
};

// Frames whose files cannot be read or do not fit the sequence (--on-bad-frame): skipped with a
// warning and listed in the report, so that one bad file does not lose a long run; or, with
// stop, the end of the run before anything is written. Frames read with non-finite pixels are
// warned of and listed too.
class BadFrames {
 public:
  BadFrames(const io::RgbdSequence& sequence, std::size_t first, bool skip)
      : sequence_(sequence), first_(first), skip_(skip) {}

  // read() for frame i, or nullopt when it throws an intrinsic::Error and bad frames are skipped.
  template <typename Read>
  auto read(std::size_t i, Read&& read) -> std::optional<decltype(read())> {
    try {
      return read();
    } catch (const Error& e) {
      const std::string where = "frame " + std::to_string(first_ + i) + " (" + sequence_.frames()[i].name + ")";
      if (!skip_) throw Error(where + ": " + e.what() + " (--on-bad-frame skip goes on past it)");
      std::cerr << "\nwarning: " << where << " skipped: " << e.what() << "\n";
      skipped_.push_back({{"index", first_ + i}, {"name", sequence_.frames()[i].name}, {"error", e.what()}});
      return std::nullopt;
    }
  }
  const json& skipped() const { return skipped_; }
  // Warns, once per frame, of its pixels with a NaN or infinite value, and lists them for
  // report.json (non_finite_frames).
  void note_non_finite(std::size_t i, std::int64_t pixels) {
    if (pixels == 0 || !noted_.insert(i).second) return;
    const std::string& name = sequence_.frames()[i].name;
    std::cerr << "\nwarning: frame " << first_ + i << " (" << name << "): " << pixels
              << " pixels with a NaN or infinite value, read as black (colour) or invalid (depth)\n";
    non_finite_.push_back({{"index", first_ + i}, {"name", name}, {"pixels", pixels}});
  }
  const json& non_finite() const { return non_finite_; }
  void require_one_read() const {
    if (skipped_.size() == sequence_.size())
      throw Error("none of the " + std::to_string(sequence_.size()) + " frames could be read");
  }
  // The exit status: 1 when a frame was skipped, so that scripts notice.
  int exit_status() const {
    if (skipped_.empty()) return 0;
    std::cerr << skipped_.size() << " of " << sequence_.size()
              << " frames could not be read and were skipped (report.json: skipped_frames)\n";
    return 1;
  }

 private:
  const io::RgbdSequence& sequence_;
  std::size_t first_;
  bool skip_;
  json skipped_ = json::array();
  std::set<std::size_t> noted_;
  json non_finite_ = json::array();
};

tracking::ReconstructionOptions reconstruction_options(const Settings& settings) {
  tracking::ReconstructionOptions options;
  options.volume.voxel_size = settings.voxel_size;
  options.volume.truncation = settings.truncation.value_or(4.0f * settings.voxel_size);
  options.volume.max_blocks = settings.max_blocks;
  if (settings.max_memory_mb) options.volume.max_bytes = static_cast<std::size_t>(*settings.max_memory_mb * 1e6);
  options.volume.depth_min = options.icp.depth_min = options.raycast.depth_min = settings.depth_min;
  options.volume.depth_max = options.icp.depth_max = options.raycast.depth_max = settings.depth_max;
  options.volume.attributes = !settings.reconstruct_only;
  options.raycast.attributes = false;  // the tracker reads geometry only
  options.validate();
  return options;
}

void write_json(const fs::path& path, const json& value) { io::write_text_atomically(path, value.dump(1) + "\n"); }

// Whether a pixel's depth lies in [--depth-min, --depth-max], the range every stage uses.
bool has_depth_in_range(const ImageF& depth, const Settings& settings) {
  return std::any_of(depth.values().begin(), depth.values().end(),
                     [&](float z) { return z >= settings.depth_min && z <= settings.depth_max; });
}

// Without one depth pixel in range nothing is tracked, fused or stroked, and an empty model is no
// result: the depth files, their scale or the range is wrong.
void require_depth_in_range(bool any, const io::RgbdSequence& sequence, const Settings& settings) {
  if (any) return;
  std::ostringstream text;
  text << "none of the " << sequence.size() << " frames has a depth value within --depth-min " << settings.depth_min
       << " m and --depth-max " << settings.depth_max << " m at " << sequence.depth_scale()
       << " units per metre (--depth-scale): " << sequence.frames().front().depth_path.string();
  if (sequence.size() > 1) text << " to " << sequence.frames().back().depth_path.string();
  throw Error(text.str());
}

struct OpenedSequence {
  io::RgbdSequence sequence;
  std::size_t first = 0;  // index in the whole sequence of the first selected frame
};

OpenedSequence open_sequence(const Settings& settings) {
  io::RgbdSequenceOptions sequence_options;
  if (settings.intrinsics) sequence_options.camera = parse_intrinsics(*settings.intrinsics);
  sequence_options.depth_scale = settings.depth_scale;
  OpenedSequence opened{io::RgbdSequence::open(settings.sequence, sequence_options), 0};
  if (settings.frames) {
    const auto [first, last] = parse_frames(*settings.frames, opened.sequence.size());
    opened.sequence.restrict_to(first, last);
    opened.first = first;
  }
  if (settings.poses == "groundtruth" && !opened.sequence.has_ground_truth())
    throw InvalidArgument("--poses groundtruth: " + settings.sequence.string() + " has no ground-truth pose for every frame");
  return opened;
}

json camera_json(const PinholeCamera& camera) {
  return {{"width", camera.width}, {"height", camera.height}, {"fx", camera.fx}, {"fy", camera.fy},
          {"cx", camera.cx}, {"cy", camera.cy}};
}

int run_reconstruction(const Settings& settings, const fs::path& output) {
  OpenedSequence opened = open_sequence(settings);
  const io::RgbdSequence& sequence = opened.sequence;
  const bool given_poses = settings.poses == "groundtruth";

  const tracking::ReconstructionOptions options = reconstruction_options(settings);
  // The world frame of the ground truth when there is one, so that outputs compare directly.
  const auto& first_pose = sequence.frames().front().world_from_camera;
  tracking::Reconstruction reconstruction(sequence.camera(), options,
                                          first_pose ? first_pose->cast<float>() : Rigid3f::Identity());

  std::vector<TumPose> trajectory;
  std::vector<double> integrate_ms, raycast_ms, icp_ms;
  std::vector<std::size_t> lost;
  std::int64_t dropped_blocks = 0;
  bool capacity_warned = false;
  json per_frame = json::array();
  BadFrames bad_frames(sequence, opened.first, settings.on_bad_frame == "skip");
  bool any_depth = false;
  {
    tools::Progress progress("reconstruct", sequence.size());
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const io::RgbdFrameInfo& info = sequence.frames()[i];
      std::int64_t non_finite = 0;
      const std::optional<ImageF> depth = bad_frames.read(i, [&] { return sequence.load_depth(i, &non_finite); });
      if (!depth) {
        progress.advance();
        continue;
      }
      bad_frames.note_non_finite(i, non_finite);
      any_depth = any_depth || has_depth_in_range(*depth, settings);
      std::optional<Rigid3f> pose;
      if (given_poses) pose = info.world_from_camera->cast<float>();
      const tracking::FrameResult result = reconstruction.add_frame(*depth, pose);
      trajectory.push_back(to_tum(info.timestamp, result.world_from_camera.cast<double>()));
      json frame = {{"index", i}, {"timestamp", info.timestamp}, {"name", info.name}};
      if (result.tracked) {
        icp_ms.push_back(1000.0 * result.icp.seconds);
        frame["tracking"] = to_string(result.icp.status);
        frame["inlier_ratio"] = result.icp.inlier_ratio;
        frame["icp_ms"] = 1000.0 * result.icp.seconds;
        if (result.raycast_seconds > 0.0) {
          raycast_ms.push_back(1000.0 * result.raycast_seconds);
          frame["raycast_ms"] = 1000.0 * result.raycast_seconds;
        }
        if (result.lost()) lost.push_back(i);
      }
      if (result.integrated) {
        const double ms = 1000.0 * (result.integration.allocate_seconds + result.integration.update_seconds);
        integrate_ms.push_back(ms);
        frame["integrate_ms"] = ms;
        frame["blocks"] = result.integration.touched_blocks;
        dropped_blocks += result.integration.dropped_blocks;
        if (result.integration.capacity_reached && !capacity_warned) {
          capacity_warned = true;
          std::cerr << "warning: the volume is full (" << options.volume.block_capacity() << " blocks, "
                    << static_cast<double>(reconstruction.volume().memory_bytes()) / 1e6
                    << " MB; see --max-blocks, --max-memory) from frame " << i
                    << " on; surfaces outside the allocated blocks are not reconstructed\n";
        }
      }
      per_frame.push_back(std::move(frame));
      progress.advance();
    }
  }
  bad_frames.require_one_read();
  require_depth_in_range(any_depth, sequence, settings);

  io::write_tum_trajectory(output / "trajectory.txt", trajectory);
  const volume::TriangleMesh mesh = volume::extract_mesh(reconstruction.volume());
  io::write_ply(output / "mesh.ply", volume::to_ply(mesh));

  const volume::TsdfVolume& volume = reconstruction.volume();
  const PinholeCamera& camera = sequence.camera();
  json report = {
      {"sequence", settings.sequence.string()},
      {"layout", io::to_string(sequence.layout())},
      {"frames", sequence.size()},
      {"camera", camera_json(camera)},
      {"depth_scale", sequence.depth_scale()},
      {"poses", settings.poses},
      {"threads", thread_count()},
      {"voxel_size", options.volume.voxel_size},
      {"truncation", options.volume.truncation},
      {"median_ms", {{"integrate", median(integrate_ms)}, {"raycast", median(raycast_ms)}, {"icp", median(icp_ms)}}},
      {"blocks", volume.block_count()},
      {"voxels", volume.voxel_count()},
      {"bytes_per_voxel", options.volume.bytes_per_voxel()},
      {"bytes", volume.memory_bytes()},
      {"max_blocks", options.volume.max_blocks},
      {"max_bytes", options.volume.max_bytes},
      {"block_capacity", options.volume.block_capacity()},
      {"capacity_reached", volume.capacity_reached()},
      {"dropped_blocks", dropped_blocks},
      {"tracking_failures", lost.size()},
      {"lost_frames", lost},
      {"skipped_frames", bad_frames.skipped()},
      {"non_finite_frames", bad_frames.non_finite()},
      {"mesh", {{"vertices", mesh.positions.size()}, {"triangles", mesh.faces.size()}}},
      {"per_frame", per_frame},
  };
  write_json(output / "report.json", report);
  std::cerr << sequence.size() << " frames, " << lost.size() << " tracking failures, " << volume.block_count()
            << " blocks, mesh " << mesh.brief() << "; median ms: integrate " << median(integrate_ms) << ", raycast "
            << median(raycast_ms) << ", icp " << median(icp_ms) << "\n";
  return bad_frames.exit_status();
}


// The strokes of the file, checked against the selected frames; empty with --no-strokes.
std::vector<io::Stroke> read_video_strokes(const Settings& settings, const OpenedSequence& opened) {
  if (settings.strokes.empty() || settings.no_strokes) return {};
  std::vector<io::Stroke> strokes = io::read_strokes(settings.strokes);
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const std::string where = settings.strokes.string() + ": strokes[" + std::to_string(k) + "]";
    if (!strokes[k].frame)
      throw InvalidArgument(where + " has no \"frame\": a video stroke says which frame it was drawn on");
    const auto frame = static_cast<std::size_t>(*strokes[k].frame);
    if (frame < opened.first || frame >= opened.first + opened.sequence.size())
      throw InvalidArgument(where + ".frame " + std::to_string(frame) + " is not among the frames processed (" +
                            std::to_string(opened.first) + " to " +
                            std::to_string(opened.first + opened.sequence.size() - 1) + ")");
  }
  if (strokes.size() > strokes::kMaxStrokes)
    throw InvalidArgument(settings.strokes.string() + ": " + std::to_string(strokes.size()) + " strokes, more than the " +
                          std::to_string(strokes::kMaxStrokes) + " a scene model holds (stroke ids are one byte)");
  return strokes;
}

// One pass's counts and per-stage medians (milliseconds), for the report.
json pass_json(const video::VideoSummary& summary) {
  const video::StageSeconds m = summary.median();
  return {{"median_ms",
           {{"track", 1e3 * m.track}, {"raycast", 1e3 * m.raycast}, {"stroke_map", 1e3 * m.stroke_map},
            {"decompose", 1e3 * m.decompose}, {"fuse", 1e3 * m.fuse}, {"total", 1e3 * m.total},
            {"decompose_warm", 1e3 * summary.median_warm_decompose()},
            {"decompose_cold", 1e3 * summary.median_cold_decompose()}}},
          {"warm_frames", summary.warm_frames()},
          {"tracking_failures", summary.lost_frames()}};
}

json frame_json(std::size_t index, const video::FrameResult& frame, const io::RgbdFrameInfo& info) {
  json out = {{"index", index}, {"name", info.name}, {"timestamp", info.timestamp}};
  if (frame.tracked) out["tracking"] = tracking::to_string(frame.tracking);
  out["warm"] = frame.warm;
  out["model_pixels"] = frame.model_pixels;
  out["fused_pixels"] = frame.fused_pixels;
  json seen = json::object();
  const std::vector<std::size_t> counts = frame.strokes.pixel_counts();
  for (std::size_t k = 0; k < counts.size(); ++k)
    if (counts[k] > 0) seen[std::to_string(k + 1)] = counts[k];
  out["stroke_pixels"] = seen;
  out["energy"] = {{"initial", frame.decomposition.summary.initial_energy.total},
                   {"final", frame.decomposition.summary.final_energy.total}};
  out["ms"] = {{"track", 1e3 * frame.seconds.track}, {"raycast", 1e3 * frame.seconds.raycast},
               {"stroke_map", 1e3 * frame.seconds.stroke_map}, {"decompose", 1e3 * frame.seconds.decompose},
               {"fuse", 1e3 * frame.seconds.fuse}, {"total", 1e3 * frame.seconds.total}};
  return out;
}

void write_frame(const fs::path& output, const Settings& settings, const io::RgbdFrameInfo& info, const ImageF& rgb,
                 const video::FrameResult& frame) {
  io::IntrinsicLayers layers;
  layers.input = rgb;
  layers.albedo = frame.decomposition.albedo;
  layers.shading = frame.decomposition.shading;
  if (!frame.strokes.empty()) layers.stroke_id = frame.strokes.id;
  layers.metadata["method"] = "meka2017-video";
  layers.metadata["source"] = info.color_path.filename().string();
  layers.metadata["options"] = settings.video.solver.to_string() + (settings.no_fusion ? " fusion=off" : " fusion=on");
  layers.metadata["normalisation"] =
      "the first frame's albedo scaled so that its 99th percentile of max(R,G,B) is 1; later frames inherit "
      "the scale through the fused reflectance";
  io::write_layers(output / "frames" / (info.name + ".exr"), layers);
  if (settings.previews) io::write_previews(output / "previews" / info.name, layers);
}

int run_video(const Settings& settings, const fs::path& output) {
  OpenedSequence opened = open_sequence(settings);
  const io::RgbdSequence& sequence = opened.sequence;
  const std::vector<io::Stroke> strokes = read_video_strokes(settings, opened);
  const bool given_poses = settings.poses == "groundtruth";

  video::VideoOptions options = settings.video;
  options.reconstruction = reconstruction_options(settings);
  options.fusion = !settings.no_fusion;
  options.strokes = !settings.no_strokes;
  options.validate();
  const auto& first_pose = sequence.frames().front().world_from_camera;
  video::IntrinsicVideo video(sequence.camera(), options, first_pose ? first_pose->cast<float>() : Rigid3f::Identity());

  // The strokes name frames of the whole sequence; the passes count from the first selected one.
  std::vector<io::Stroke> placed_strokes = strokes;
  for (io::Stroke& stroke : placed_strokes) *stroke.frame -= static_cast<int>(opened.first);
  BadFrames bad_frames(sequence, opened.first, settings.on_bad_frame == "skip");
  bool any_depth = false;
  auto load = [&](std::size_t i) -> std::optional<video::RgbdInput> {
    std::optional<io::RgbdFrame> frame = bad_frames.read(i, [&] { return sequence.load(i); });
    if (!frame) return std::nullopt;
    bad_frames.note_non_finite(i, frame->non_finite_pixels);
    any_depth = any_depth || has_depth_in_range(frame->depth, settings);
    video::RgbdInput input{std::move(frame->color), std::move(frame->depth), std::nullopt};
    if (given_poses) input.world_from_camera = sequence.frames()[i].world_from_camera->cast<float>();
    return input;
  };

  video::VideoSummary first_pass, second_pass;
  json stroke_reports = json::array();
  json per_frame = json::array();
  std::optional<tools::Progress> progress;
  video::SequenceCallbacks callbacks;
  int pass_now = 0;
  callbacks.frame_done = [&](int pass, std::size_t i, const video::RgbdInput& input, const video::FrameResult& result) {
    if (pass != pass_now) {  // the pass's first frame that could be read
      pass_now = pass;
      progress.reset();
      // Pass 2 reads only the frames that pass 1 could.
      progress.emplace(pass == 1 ? "pass 1: reconstruct and fuse" : "pass 2: decompose",
                       sequence.size() - (pass == 1 ? 0 : bad_frames.skipped().size()));
      if (pass == 2) {  // nothing is written before the first pass and the strokes succeeded
        fs::create_directories(output / "frames");
        if (settings.previews) fs::create_directories(output / "previews");
      }
    }
    if (pass == 1) {
      first_pass.add(result);
    } else {
      second_pass.add(result);
      const io::RgbdFrameInfo& info = sequence.frames()[i];
      write_frame(output, settings, info, input.rgb, result);
      per_frame.push_back(frame_json(opened.first + i, result, info));
    }
    progress->advance();
  };
  callbacks.stroke_placed = [&](std::size_t k, const video::StrokeResult& placed) {
    progress.reset();
    json entry = {{"id", placed.id}, {"type", io::to_string(strokes[k].type)}, {"frame", *strokes[k].frame},
                  {"surface_points", placed.brush.surface_points}, {"missed_points", placed.brush.missed_points},
                  {"voxels", placed.brush.voxels}};
    if (placed.fill)
      entry["fill"] = {{"seeds", placed.fill->seeds}, {"filled", placed.fill->filled}, {"rounds", placed.fill->rounds},
                       {"size_limit_reached", placed.fill->size_limit_reached}, {"ms", 1000.0 * placed.fill->seconds}};
    if (placed.brush.voxels == 0)
      std::cerr << "warning: stroke " << k << " (frame " << *strokes[k].frame
                << ") lies on no reconstructed surface and constrains nothing\n";
    std::cerr << placed.brief() << "\n";
    stroke_reports.push_back(std::move(entry));
  };
  const video::SequenceResult passes =
      video::decompose_sequence(video, sequence.size(), load, placed_strokes, callbacks);
  progress.reset();
  bad_frames.require_one_read();
  require_depth_in_range(any_depth, sequence, settings);
  const std::vector<std::optional<Rigid3f>>& poses = passes.poses;

  std::vector<TumPose> trajectory;
  for (std::size_t i = 0; i < sequence.size(); ++i)
    if (poses[i]) trajectory.push_back(to_tum(sequence.frames()[i].timestamp, poses[i]->cast<double>()));
  io::write_tum_trajectory(output / "trajectory.txt", trajectory);
  const volume::TriangleMesh mesh = video.mesh();
  io::write_ply(output / "mesh.ply", volume::to_ply(mesh));

  const volume::TsdfVolume& volume = video.volume();
  const json report = {
      {"sequence", settings.sequence.string()},
      {"layout", io::to_string(sequence.layout())},
      {"frames", sequence.size()},
      {"camera", camera_json(sequence.camera())},
      {"poses", settings.poses},
      {"threads", thread_count()},
      {"fusion", options.fusion},
      {"strokes_enabled", options.strokes},
      {"solver", options.solver.to_string()},
      {"warm_levels", options.warm_levels},
      {"voxel_size", options.reconstruction.volume.voxel_size},
      {"blocks", volume.block_count()},
      {"bytes_per_voxel", options.reconstruction.volume.bytes_per_voxel()},
      {"bytes", volume.memory_bytes()},
      {"capacity_reached", volume.capacity_reached()},
      {"pass1", pass_json(first_pass)},
      {"pass2", pass_json(second_pass)},
      {"strokes", stroke_reports},
      {"skipped_frames", bad_frames.skipped()},
      {"non_finite_frames", bad_frames.non_finite()},
      {"mesh", {{"vertices", mesh.positions.size()}, {"triangles", mesh.faces.size()}}},
      {"per_frame", per_frame},
  };
  write_json(output / "report.json", report);
  std::cerr << "pass 1: " << first_pass.brief() << "\npass 2: " << second_pass.brief() << "\n"
            << strokes.size() << " strokes, mesh " << mesh.brief() << "\n";
  return bad_frames.exit_status();
}

int run(const Settings& settings) {
  // Written beside the output folder and moved into it once whole: a failed run (a full disk, a
  // bad frame with --on-bad-frame stop) adds nothing to it; files of earlier runs stay.
  tools::StagedFolder staged(settings.output, tools::StagedFolder::Existing::kMerge);
  try {
    const int status =
        settings.reconstruct_only ? run_reconstruction(settings, staged.path()) : run_video(settings, staged.path());
    staged.commit();
    return status;
  } catch (const std::exception& e) {
    throw Error(staged.for_target(e.what()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "Scene-level intrinsic video of a static RGB-D sequence (Meka et al. 2017): every frame is split into "
      "albedo (reflectance) and grey shading, with reflectance fused per voxel of a reconstructed model and "
      "user strokes stored in 3D and re-projected into every frame.\n"
      "Pass 1 tracks the camera (projective ICP, frame to model), reconstructs a voxel-hashed TSDF and fuses "
      "each frame's reflectance into it; then the strokes (--strokes, each on the frame it names) are placed on "
      "the model and flood-filled where they ask; pass 2 decomposes every frame again with the strokes and the "
      "stabilisation term. Writes OUT/frames/<colour file stem>.exr (R,G,B, albedo.*, shading.*, stroke.id), "
      "OUT/previews/*.png, OUT/mesh.ply (vertex colour: the fused albedo), OUT/trajectory.txt (TUM) and "
      "OUT/report.json (per-stage medians, energies, strokes).\n"
      "With --reconstruct-only: tracking and geometry only (trajectory, mesh, report).",
      "intrinsic-rgbd");
  app.footer(
      "SEQUENCE is a TUM RGB-D folder (rgb.txt, depth.txt [associations.txt] [groundtruth.txt]), a 7-Scenes\n"
      "folder (frame-NNNNNN.color.png/.depth.png/.pose.txt, camera-intrinsics.txt beside it) or color/ + depth/\n"
      "folders with camera.json. The first frame is placed at its ground-truth pose when the sequence has\n"
      "one (so the outputs share the ground truth's world frame), else at the identity.\n"
      "Strokes are the JSON stroke files of docs/strokes.md; in a video every stroke names its \"frame\"\n"
      "(the index in the whole sequence).\n\n"
      "Examples:\n"
      "  intrinsic-rgbd room/ -o out/room --strokes room-strokes.json --threads 2\n"
      "  intrinsic-rgbd room/ -o out/room-alone --no-fusion        (every frame on its own: the baseline)\n"
      "  intrinsic-rgbd room/ -o out/room-geometry --reconstruct-only");
  Settings settings;
  app.add_option("SEQUENCE", settings.sequence, "The RGB-D sequence folder")->required()->check(CLI::ExistingDirectory);
  app.add_option("-o,--output", settings.output, "Output folder (created if missing; written only by a run that succeeds)")
      ->required();
  app.add_option("--strokes", settings.strokes, "User strokes, JSON (docs/strokes.md), each with its \"frame\"")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-strokes", settings.no_strokes, "Ignore --strokes");
  app.add_flag("--no-fusion", settings.no_fusion,
               "Decompose every frame on its own: no stabilisation by or initialisation from the fused reflectance");
  app.add_flag("!--no-previews", settings.previews, "Do not write the PNG previews");
  app.add_flag("--reconstruct-only", settings.reconstruct_only, "Track and fuse geometry only; no decomposition");
  app.add_option("--poses", settings.poses, "track: ICP against the model; groundtruth: the sequence's poses")
      ->check(CLI::IsMember({"track", "groundtruth"}))
      ->capture_default_str();
  app.add_option("--voxel-size", settings.voxel_size, "Voxel edge, metres")->check(tools::kPositiveNumber)->capture_default_str();
  app.add_option("--truncation", settings.truncation, "TSDF truncation, metres (default: 4 voxels)")
      ->check(tools::kPositiveNumber);
  app.add_option("--depth-scale", settings.depth_scale,
                 "Depth PNG units per metre (default: camera.json's, else 5000 for TUM, 1000 otherwise)")
      ->check(tools::kPositiveNumber);
  app.add_option("--depth-min", settings.depth_min, "Nearest depth used, metres")->check(tools::kPositiveNumber)->capture_default_str();
  app.add_option("--depth-max", settings.depth_max, "Farthest depth used (integration, tracking, ray casting), metres")
      ->check(tools::kPositiveNumber)
      ->capture_default_str();
  app.add_option("--intrinsics", settings.intrinsics, "fx,fy,cx,cy overriding the sequence's camera file");
  app.add_option("--frames", settings.frames, "Frames A:B (B excluded; either may be left out)");
  app.add_option("--on-bad-frame", settings.on_bad_frame,
                 "A frame whose colour or depth cannot be read or has the wrong size: skip it with a warning, "
                 "list it in report.json and exit 1 after writing everything else (skip: one bad file must not "
                 "lose a long run), or stop the run there, writing nothing")
      ->capture_default_str()
      ->check(CLI::IsMember({"skip", "stop"}));
  app.add_option("--max-blocks", settings.max_blocks, "Capacity of the volume in 8^3-voxel blocks")
      ->check(tools::kPositiveNumber)
      ->capture_default_str();
  app.add_option("--max-memory", settings.max_memory_mb,
                 "Capacity of the volume in MB (10^6 bytes) of voxels, blocks and hash (default: no bound beyond "
                 "--max-blocks)")
      ->check(tools::kPositiveNumber);
  video::VideoOptions& v = settings.video;
  app.add_option("--w-stab", v.solver.w_stab, "Weight of the stabilisation term (eq. 8; the paper: 10)")
      ->capture_default_str();
  app.add_option("--w-user", v.solver.w_user, "Weight of user strokes (eq. 7)")->capture_default_str();
  app.add_option("--levels", v.solver.levels, "Pyramid levels of a cold frame (no fused model yet)")->capture_default_str();
  app.add_option("--warm-levels", v.warm_levels, "Pyramid levels of a frame started from the fused model (0: --levels)")
      ->capture_default_str();
  app.add_option("--warm-irls", v.warm_irls_iterations,
                 "IRLS iterations per level of a frame started from the fused model (0: as cold frames; 3: about "
                 "30 % faster)")
      ->capture_default_str();
  app.add_option("--fill-epsilon", v.fill.epsilon, "Flood fill: largest RGB distance to the stroke's mean reflectance")
      ->check(tools::kPositiveNumber)
      ->capture_default_str();
  tools::add_threads_option(app);
  return tools::run_tool(app, argc, argv, [&] { return run(settings); });
}
