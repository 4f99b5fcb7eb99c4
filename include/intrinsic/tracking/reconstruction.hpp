#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/tracking/icp.hpp"
#include "intrinsic/volume/raycast.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::tracking {

struct ReconstructionOptions {
  volume::VolumeOptions volume;
  volume::RaycastOptions raycast;
  IcpOptions icp;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

struct FrameResult {
  Rigid3f world_from_camera = Rigid3f::Identity();
  bool tracked = false;  // ICP ran (not for the first frame or a given pose)
  IcpSummary icp;        // when tracked
  bool integrated = false;
  volume::IntegrationSummary integration;  // when integrated
  double raycast_seconds = 0.0;  // the model ray-cast this frame was tracked against (0 if reused)
  bool lost() const { return tracked && !icp.ok(); }

  std::string brief() const;
};

// KinectFusion-style reconstruction of a static scene (the paper's Sect. 4): each depth map is
// tracked frame to model against a ray-cast of the volume from the previous frame's pose, then
// fused at the tracked pose. A frame whose tracking is lost is not fused and leaves the pose
// where it was, so the next frame is tracked from the last good pose against the same model.
class Reconstruction {
 public:
  // The first frame is placed at `first_world_from_camera`.
  Reconstruction(const PinholeCamera& camera, const ReconstructionOptions& options = {},
                 const Rigid3f& first_world_from_camera = Rigid3f::Identity());

  // Tracks the frame (unless `world_from_camera` is given, e.g. ground truth, or it is the first
  // frame) and fuses it with its attributes unless tracking was lost.
  FrameResult add_frame(const ImageF& depth, const std::optional<Rigid3f>& world_from_camera = std::nullopt,
                        const volume::FrameAttributes& attributes = {});

  // The two halves of add_frame, for pipelines that compute attributes between them.
  // track() estimates the pose of a depth map (the first frame gets the initial pose) and makes it
  // the current pose when tracking succeeds, and place() starts a frame at a given pose;
  // integrate() fuses a depth map at a pose.
  FrameResult track(const ImageF& depth);
  // Starts a frame at a given pose (ground truth, a first pass), which becomes the current pose.
  FrameResult place(const Rigid3f& world_from_camera);
  volume::IntegrationSummary integrate(const ImageF& depth, const Rigid3f& world_from_camera,
                                       const volume::FrameAttributes& attributes = {});

  const volume::TsdfVolume& volume() const { return volume_; }
  volume::TsdfVolume& volume() { return volume_; }
  const PinholeCamera& camera() const { return camera_; }
  const ReconstructionOptions& options() const { return options_; }
  // The pose of the last frame that was tracked, given or placed.
  const Rigid3f& current_pose() const { return pose_; }
  std::int64_t frames() const { return frames_; }
  std::int64_t lost_frames() const { return lost_frames_; }

 private:
  PinholeCamera camera_;
  ReconstructionOptions options_;
  volume::TsdfVolume volume_;
  IcpTracker tracker_;
  Rigid3f pose_;
  std::int64_t frames_ = 0;
  std::int64_t lost_frames_ = 0;
  // The ray-cast of the volume from model_pose_; stale once the volume changes.
  std::optional<volume::RaycastResult> model_;
  Rigid3f model_pose_ = Rigid3f::Identity();
  bool model_stale_ = true;
};

}  // namespace intrinsic::tracking
