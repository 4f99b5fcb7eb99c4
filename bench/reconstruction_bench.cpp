// Reconstruction benchmark: speed of integration, ray casting and ICP on the real 7-Scenes frames
// (the frames the peers are timed on), trajectory accuracy (ATE) on the rendered room (clean and
// noisy depth) and on 7-Scenes, surface error of the room's mesh against the ground-truth
// surface, and what the compact TSDF storage costs against float storage.
//
//   reconstruction_bench --data DIR [--threads 2] [--repeat 3] [--speed-only] [--json out.json]
//
// bench/run_reconstruction_bench.sh runs it beside the peers (Open3D, OpenCV) and tabulates.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "bench_data.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/statistics.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/tracking/reconstruction.hpp"
#include "intrinsic/volume/mesh.hpp"
#include "intrinsic/volume/raycast.hpp"

namespace {

using namespace intrinsic;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

struct Sequence {
  std::string name;
  PinholeCamera camera;
  std::vector<ImageF> depth;
  std::vector<Rigid3f> truth;  // camera-to-world
};

// The sequence's frames with ground truth; `depth_folder` replaces the depth files' folder
// (synth-room keeps its noisy depth in depth_noisy/ under the same names).
Sequence load(const std::string& name, const fs::path& folder, const std::string& depth_folder = "") {
  const io::RgbdSequence sequence = io::RgbdSequence::open(folder);
  Sequence out{name, sequence.camera(), {}, {}};
  for (const io::RgbdFrameInfo& frame : sequence.frames()) {
    fs::path path = frame.depth_path;
    if (!depth_folder.empty()) path = path.parent_path().parent_path() / depth_folder / path.filename();
    out.depth.push_back(io::read_depth(path, sequence.depth_scale()));
    out.truth.push_back(frame.world_from_camera.value().cast<float>());
  }
  return out;
}

tracking::ReconstructionOptions options_for(float depth_max, bool attributes = false,
                                            volume::TsdfPrecision precision = volume::TsdfPrecision::kInt16) {
  tracking::ReconstructionOptions options;
  options.volume.depth_max = options.icp.depth_max = options.raycast.depth_max = depth_max;
  options.volume.attributes = options.raycast.attributes = attributes;
  options.volume.tsdf_precision = precision;
  return options;
}

// Per-frame timings with the sequence's poses: integrate frame k, ray-cast at pose k, track frame
// k+1 against that ray-cast from pose k (so ICP's work matches tracking at 30 Hz). Then, as when
// a camera comes back to a scanned scene, a ray-cast at every pose against the whole volume.
json speed(const Sequence& sequence, const tracking::ReconstructionOptions& options, int repeat) {
  std::vector<double> integrate, allocate, raycast, icp, revisit;
  std::int64_t blocks = 0;
  std::size_t bytes = 0;
  for (int r = 0; r < repeat; ++r) {
    volume::TsdfVolume volume(options.volume);
    tracking::IcpTracker tracker(options.icp);
    volume::RaycastResult model;
    for (std::size_t k = 0; k < sequence.depth.size(); ++k) {
      const volume::IntegrationSummary summary = volume.integrate(sequence.depth[k], sequence.camera, sequence.truth[k]);
      integrate.push_back(1000.0 * (summary.allocate_seconds + summary.update_seconds));
      allocate.push_back(1000.0 * summary.allocate_seconds);
      volume::raycast(volume, sequence.camera, sequence.truth[k], options.raycast, model);
      raycast.push_back(1000.0 * model.seconds);
      if (k + 1 < sequence.depth.size())
        icp.push_back(1000.0 * tracker.track(sequence.depth[k + 1], sequence.camera, model, sequence.camera,
                                             sequence.truth[k], sequence.truth[k])
                                   .seconds);
    }
    for (const Rigid3f& pose : sequence.truth) {
      volume::raycast(volume, sequence.camera, pose, options.raycast, model);
      revisit.push_back(1000.0 * model.seconds);
    }
    blocks = volume.block_count();
    bytes = volume.memory_bytes();
  }
  return {{"frames", sequence.depth.size()},
          {"repeat", repeat},
          {"integrate_ms", median(integrate)},
          {"allocate_ms", median(allocate)},
          {"raycast_ms", median(raycast)},
          {"raycast_revisit_ms", median(revisit)},
          {"icp_ms", median(icp)},
          {"blocks", blocks},
          {"bytes_per_voxel", options.volume.bytes_per_voxel()},
          {"bytes", bytes}};
}

// Absolute trajectory error: RMSE of the camera positions after aligning the first pose.
json trajectory_error(const std::vector<Rigid3f>& estimate, const std::vector<Rigid3f>& truth) {
  const Rigid3d align = truth.front().cast<double>() * estimate.front().cast<double>().inverse();
  double sum = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    const double e = ((align * estimate[k].cast<double>()).translation() - truth[k].cast<double>().translation()).norm();
    sum += e * e;
    worst = std::max(worst, e);
  }
  return {{"ate_rmse_m", std::sqrt(sum / static_cast<double>(estimate.size()))}, {"ate_max_m", worst}};
}

// Distance of each mesh vertex to the ground-truth surface, seen as the clean depth maps of the
// rendered sequence: per frame that sees the vertex (not hidden behind the surface there), the
// distance to the tangent plane at the pixel it projects to (plane from the neighbouring
// pixels); the smallest over those frames.
json surface_error(const volume::TriangleMesh& mesh, const Sequence& clean, float voxel_size) {
  const PinholeCamera& camera = clean.camera;
  std::vector<Rigid3f> camera_from_world;
  for (const Rigid3f& pose : clean.truth) camera_from_world.push_back(pose.inverse());
  std::vector<double> distances(mesh.positions.size(), -1.0);
  parallel_for(static_cast<std::int64_t>(mesh.positions.size()), [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t i = first; i < last; ++i) {
      double best = -1.0;
      for (std::size_t k = 0; k < clean.depth.size(); ++k) {
        const Eigen::Vector3f p = camera_from_world[k] * mesh.positions[static_cast<std::size_t>(i)];
        if (p.z() <= 0.0f) continue;
        const Eigen::Vector2f uv = camera.project(p);
        const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
        if (x < 1 || y < 1 || x + 1 >= camera.width || y + 1 >= camera.height) continue;
        const ImageF& depth = clean.depth[k];
        const float d = depth(x, y);
        if (d <= 0.0f || p.z() > d + 0.03f) continue;  // no surface, or the vertex is hidden there
        const float around[4] = {depth(x - 1, y), depth(x + 1, y), depth(x, y - 1), depth(x, y + 1)};
        bool smooth = true;
        for (const float a : around) smooth = smooth && a > 0.0f && std::abs(a - d) < 0.02f * d;
        if (!smooth) continue;
        auto point = [&](int u, int v) { return camera.unproject(static_cast<float>(u), static_cast<float>(v), depth(u, v)); };
        const Eigen::Vector3f n = (point(x + 1, y) - point(x - 1, y)).cross(point(x, y + 1) - point(x, y - 1)).normalized();
        const double distance = std::abs(n.dot(p - point(x, y)));
        if (best < 0.0 || distance < best) best = distance;
      }
      distances[static_cast<std::size_t>(i)] = best;
    }
  });
  std::vector<double> seen;
  for (const double d : distances)
    if (d >= 0.0) seen.push_back(d);
  std::sort(seen.begin(), seen.end());
  auto at = [&](double p) { return seen.empty() ? 0.0 : seen[static_cast<std::size_t>(p * static_cast<double>(seen.size() - 1))]; };
  return {{"vertices", mesh.positions.size()},
          {"compared", seen.size()},
          {"median_m", at(0.5)},
          {"median_voxels", at(0.5) / voxel_size},
          {"p90_m", at(0.9)},
          {"p99_m", at(0.99)}};
}

struct Run {
  std::vector<Rigid3f> poses;
  volume::TriangleMesh mesh;
  std::int64_t lost = 0;
  double icp_ms = 0.0;
};

Run reconstruct(const Sequence& sequence, const tracking::ReconstructionOptions& options, bool given_poses) {
  tracking::Reconstruction reconstruction(sequence.camera, options, sequence.truth.front());
  Run run;
  std::vector<double> icp;
  for (std::size_t k = 0; k < sequence.depth.size(); ++k) {
    const tracking::FrameResult result =
        reconstruction.add_frame(sequence.depth[k], given_poses ? std::optional(sequence.truth[k]) : std::nullopt);
    run.poses.push_back(result.world_from_camera);
    if (result.tracked) icp.push_back(1000.0 * result.icp.seconds);
    run.lost += result.lost();
  }
  run.icp_ms = median(icp);
  run.mesh = volume::extract_mesh(reconstruction.volume());
  return run;
}

// Prints the results and, with a path, writes them there too; the exit status.
int write(const json& results, const std::string& json_path) {
  const std::string text = results.dump(1);
  std::cout << text << "\n";
  if (!json_path.empty()) std::ofstream(json_path) << text << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Reconstruction benchmark (integration, ray casting, ICP; ATE; surface error)");
  std::string data, json_path;
  int threads = 2, repeat = 3;
  bool speed_only = false;
  app.add_option("--data", data,
                 "A data folder holding 7scenes-tsdf-fusion/rgbd-frames/ (7-Scenes layout: frame-N.color.png, "
                 "frame-N.depth.png, frame-N.pose.txt; camera-intrinsics.txt beside it) and, unless --speed-only, "
                 "synth-room/ (TUM layout with depth/, depth_noisy/, groundtruth.txt, camera.json)")
      ->required();
  app.add_option("--threads", threads, "Threads")->capture_default_str();
  app.add_option("--repeat", repeat, "Passes over the 7-Scenes frames for the timings")->capture_default_str();
  app.add_option("--json", json_path, "Also write the results here");
  app.add_flag("--speed-only", speed_only, "Only the 7-Scenes timings (to bracket peers in a repeat run)");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::string> needed = {"7scenes-tsdf-fusion/rgbd-frames"};
  if (!speed_only) needed.push_back("synth-room");
  if (!check_data_folder("reconstruction_bench", data, needed)) return 2;
  set_thread_count(threads);
  const fs::path root(data);

  json results = {{"threads", thread_count()}};
  const Sequence scenes = load("7scenes", root / "7scenes-tsdf-fusion" / "rgbd-frames");
  std::cerr << "speed on " << scenes.depth.size() << " 7-Scenes frames...\n";
  json& timing = results["speed_7scenes"];
  timing["geometry_int16"] = speed(scenes, options_for(4.0f), repeat);
  timing["geometry_float32"] = speed(scenes, options_for(4.0f, false, volume::TsdfPrecision::kFloat32), repeat);
  timing["with_attributes"] = speed(scenes, options_for(4.0f, true), repeat);
  if (speed_only) return write(results, json_path);

  const Sequence room_clean = load("room_clean", root / "synth-room");
  const Sequence room_noisy = load("room_noisy", root / "synth-room", "depth_noisy");
  json& accuracy = results["accuracy"];
  for (const Sequence* sequence : {&room_clean, &room_noisy, &scenes}) {
    std::cerr << "tracking " << sequence->name << "...\n";
    const Run run = reconstruct(*sequence, options_for(4.0f), false);
    json entry = trajectory_error(run.poses, sequence->truth);
    entry["frames"] = sequence->depth.size();
    entry["lost_frames"] = run.lost;
    entry["icp_ms"] = run.icp_ms;
    if (sequence != &scenes) entry["surface"] = surface_error(run.mesh, room_clean, 0.01f);
    accuracy[sequence->name] = entry;
  }
  // Far walls (3-4 m) carry 3-5 cm disparity steps in the noisy depth: the same at 3 m.
  {
    const Run run = reconstruct(room_noisy, options_for(3.0f), false);
    json entry = trajectory_error(run.poses, room_noisy.truth);
    entry["frames"] = room_noisy.depth.size();
    entry["lost_frames"] = run.lost;
    entry["icp_ms"] = run.icp_ms;
    entry["surface"] = surface_error(run.mesh, room_clean, 0.01f);
    accuracy["room_noisy_3m"] = entry;
  }
  // The surface with the ground-truth poses, and what the compact TSDF costs.
  json& storage = results["storage"];
  for (const Sequence* sequence : {&room_clean, &room_noisy})
    for (const auto precision : {volume::TsdfPrecision::kInt16, volume::TsdfPrecision::kFloat32}) {
      const Run run = reconstruct(*sequence, options_for(4.0f, false, precision), true);
      storage[sequence->name + (precision == volume::TsdfPrecision::kInt16 ? "_int16" : "_float32")] =
          surface_error(run.mesh, room_clean, 0.01f);
    }
  return write(results, json_path);
}
