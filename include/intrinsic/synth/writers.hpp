#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/synth/collection.hpp"
#include "intrinsic/synth/depth_noise.hpp"
#include "intrinsic/synth/lighting.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/scene.hpp"

namespace intrinsic::synth {

// Called after each frame or view with (done, total).
using WriteProgress = std::function<void(int done, int total)>;

struct WriteSummary {
  int frames = 0;           // frames or views rendered
  std::size_t files = 0;    // files written
  std::size_t points = 0;   // 3D points (collections)
  std::size_t observations = 0;
  double seconds = 0.0;
  std::string brief() const;
};

struct RgbdWriterOptions {
  double first_timestamp = 1700000000.0;  // s; frame k is at first_timestamp + k / frame_rate
  double frame_rate = 30.0;               // Hz
  double depth_scale = 5000.0;            // depth PNG units per metre (TUM)
  // Also write depth_noisy/ with the Kinect-like model of depth_noise.hpp, seeded by noise_seed.
  bool depth_noise = false;
  DepthNoiseOptions noise;
  std::uint64_t noise_seed = 0;
  // GT layer EXRs in half float (relative error <= 2^-11) or full float.
  bool half_float = true;

  void validate() const;
};

// An RGB-D sequence in TUM layout, as ../shared/data/synth-room: rgb/<ts>.png (8-bit sRGB),
// depth/<ts>.png (16-bit, z · depth_scale, 0 = none), optional depth_noisy/<ts>.png,
// albedo/<ts>.exr and shading/<ts>.exr (linear RGB ground truth), rgb.txt, depth.txt,
// associations.txt, groundtruth.txt (camera-to-world, TUM order), camera.json, and
// scene_info.json (objects, lights, colour-chart patches in world coordinates). <ts> is the
// timestamp with 6 decimals. Each file is written atomically; `folder` is created if needed.
WriteSummary write_rgbd_sequence(const std::filesystem::path& folder, const Scene& scene, const Lighting& lighting,
                                 const PinholeCamera& camera, const std::vector<Rigid3d>& world_from_camera,
                                 const RgbdWriterOptions& options = {}, const WriteProgress& progress = {});

struct CollectionWriterOptions {
  TrackOptions tracks;
  double depth_scale = 1000.0;  // depth PNG units per metre (millimetres, as synth-facade)
  bool half_float = true;

  void validate() const;
};

// A photo collection, as ../shared/data/synth-facade where it applies: images/<name>.png
// (8-bit sRGB, sky where nothing is hit), depth/<name>.png (z · depth_scale, 0 = sky),
// albedo/<name>.exr and shading/<name>.exr (RGB illumination; 0 on sky), sparse/ with the exact
// COLMAP text model of make_colmap_model (cameras.txt, images.txt, points3D.txt), cameras.json
// (intrinsics, per-view poses and lighting) and scene_info.json. Each file is written
// atomically; `folder` is created if needed.
WriteSummary write_photo_collection(const std::filesystem::path& folder, const Scene& scene, const PinholeCamera& camera,
                                    const std::vector<CollectionView>& views, const CollectionWriterOptions& options = {},
                                    const WriteProgress& progress = {});

// The file stem of frame k of a sequence: the timestamp with 6 decimals.
std::string timestamp_name(double timestamp);

}  // namespace intrinsic::synth
