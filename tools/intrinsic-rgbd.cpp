// intrinsic-rgbd: scene-level intrinsic video of a static RGB-D sequence. With --reconstruct-only
// it tracks the camera and fuses the depth maps into a voxel-hashed TSDF, writing the trajectory,
// the mesh and a timing report.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/ply.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/tracking/reconstruction.hpp"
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

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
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
};

tracking::ReconstructionOptions reconstruction_options(const Settings& settings) {
  tracking::ReconstructionOptions options;
  options.volume.voxel_size = settings.voxel_size;
  options.volume.truncation = settings.truncation.value_or(4.0f * settings.voxel_size);
  options.volume.max_blocks = settings.max_blocks;
  if (settings.max_memory_mb) options.volume.max_bytes = static_cast<std::size_t>(*settings.max_memory_mb * 1e6);
  options.volume.depth_min = options.icp.depth_min = options.raycast.min_depth = settings.depth_min;
  options.volume.depth_max = options.icp.depth_max = options.raycast.max_depth = settings.depth_max;
  options.volume.attributes = false;  // geometry only
  options.raycast.attributes = false;
  options.validate();
  return options;
}

int run(const Settings& settings) {
  if (!settings.reconstruct_only)
    throw InvalidArgument(
        "the intrinsic decomposition of RGB-D video is not part of this build yet; pass --reconstruct-only");
  io::RgbdSequenceOptions sequence_options;
  if (settings.intrinsics) sequence_options.camera = parse_intrinsics(*settings.intrinsics);
  sequence_options.depth_scale = settings.depth_scale;
  io::RgbdSequence sequence = io::RgbdSequence::open(settings.sequence, sequence_options);
  if (settings.frames) {
    const auto [first, last] = parse_frames(*settings.frames, sequence.size());
    sequence.restrict_to(first, last);
  }
  const bool given_poses = settings.poses == "groundtruth";
  if (given_poses && !sequence.has_ground_truth())
    throw InvalidArgument("--poses groundtruth: " + settings.sequence.string() + " has no ground-truth pose for every frame");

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
  {
    tools::Progress progress("reconstruct", sequence.size());
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const io::RgbdFrameInfo& info = sequence.frames()[i];
      const ImageF depth = io::read_depth(info.depth_path, sequence.depth_scale());
      std::optional<Rigid3f> pose;
      if (given_poses) pose = info.world_from_camera->cast<float>();
      const tracking::FrameResult result = reconstruction.add_frame(depth, pose);
      trajectory.push_back(to_tum(info.timestamp, result.world_from_camera.cast<double>()));
      json frame = {{"index", i}, {"timestamp", info.timestamp}, {"name", info.name}};
      if (result.tracked) {
        icp_ms.push_back(result.icp.milliseconds);
        frame["tracking"] = to_string(result.icp.status);
        frame["inlier_ratio"] = result.icp.inlier_ratio;
        frame["icp_ms"] = result.icp.milliseconds;
        if (result.raycast_ms > 0.0) {
          raycast_ms.push_back(result.raycast_ms);
          frame["raycast_ms"] = result.raycast_ms;
        }
        if (result.lost()) lost.push_back(i);
      }
      if (result.integrated) {
        const double ms = result.integration.allocate_ms + result.integration.update_ms;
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

  fs::create_directories(settings.output);
  io::write_tum_trajectory(settings.output / "trajectory.txt", trajectory);
  const volume::TriangleMesh mesh = volume::extract_mesh(reconstruction.volume());
  io::write_ply(settings.output / "mesh.ply", volume::to_ply(mesh));

  const volume::TsdfVolume& volume = reconstruction.volume();
  const PinholeCamera& camera = sequence.camera();
  json report = {
      {"sequence", settings.sequence.string()},
      {"layout", io::to_string(sequence.layout())},
      {"frames", sequence.size()},
      {"camera", {{"width", camera.width}, {"height", camera.height}, {"fx", camera.fx}, {"fy", camera.fy},
                  {"cx", camera.cx}, {"cy", camera.cy}}},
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
      {"mesh", {{"vertices", mesh.positions.size()}, {"triangles", mesh.faces.size()}}},
      {"per_frame", per_frame},
  };
  io::write_atomically(settings.output / "report.json", [&](const fs::path& temporary) {
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (!file) throw IoError(temporary.string() + ": cannot write");
    const std::string text = report.dump(1) + "\n";
    const bool ok = std::fwrite(text.data(), 1, text.size(), file) == text.size();
    if (std::fclose(file) != 0 || !ok) throw IoError(temporary.string() + ": write failed");
  });
  std::cerr << sequence.size() << " frames, " << lost.size() << " tracking failures, " << volume.block_count()
            << " blocks, mesh " << mesh.brief() << "; median ms: integrate " << median(integrate_ms) << ", raycast "
            << median(raycast_ms) << ", icp " << median(icp_ms) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Scene-level intrinsic video of a static RGB-D sequence (Meka et al. 2017). With "
               "--reconstruct-only: camera tracking (projective ICP, frame to model) and fusion into a "
               "voxel-hashed TSDF, written as OUT/trajectory.txt (TUM), OUT/mesh.ply and OUT/report.json.",
               "intrinsic-rgbd");
  app.footer(
      "SEQUENCE is a TUM RGB-D folder (rgb.txt, depth.txt [associations.txt] [groundtruth.txt]), a 7-Scenes\n"
      "folder (frame-NNNNNN.color.png/.depth.png/.pose.txt, camera-intrinsics.txt beside it) or color/ + depth/\n"
      "folders with camera.json. The first frame is placed at its ground-truth pose when the sequence has\n"
      "one (so the outputs share the ground truth's world frame), else at the identity.\n\n"
      "Example: intrinsic-rgbd ../shared/data/synth-room -o out/room --reconstruct-only --threads 2");
  Settings settings;
  app.add_option("SEQUENCE", settings.sequence, "The RGB-D sequence folder")->required()->check(CLI::ExistingDirectory);
  app.add_option("-o,--output", settings.output, "Output folder (created if missing)")->required();
  app.add_flag("--reconstruct-only", settings.reconstruct_only, "Track and fuse geometry only (required for now)");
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
  app.add_option("--max-blocks", settings.max_blocks, "Capacity of the volume in 8^3-voxel blocks")
      ->check(tools::kPositiveNumber)
      ->capture_default_str();
  app.add_option("--max-memory", settings.max_memory_mb,
                 "Capacity of the volume in MB (10^6 bytes) of voxels, blocks and hash (default: no bound beyond "
                 "--max-blocks)")
      ->check(tools::kPositiveNumber);
  tools::add_threads_option(app);
  return tools::run_tool(app, argc, argv, [&] { return run(settings); });
}
