#include "intrinsic/tracking/reconstruction.hpp"


namespace intrinsic::tracking {

void ReconstructionOptions::validate() const {
  volume.validate();
  raycast.validate();
  icp.validate();
}

std::string FrameResult::brief() const {
  std::string text = tracked ? "tracked (" + icp.brief() + ")" : "placed";
  if (integrated) text += "; integrated " + integration.brief();
  if (lost()) text += "; tracking lost, not integrated";
  return text;
}

Reconstruction::Reconstruction(const PinholeCamera& camera, const ReconstructionOptions& options,
                               const Rigid3f& first_world_from_camera)
    : camera_(camera), options_(options), volume_(options.volume), tracker_(options.icp), pose_(first_world_from_camera) {
  camera_.validate();
  options_.validate();
}

FrameResult Reconstruction::track(const ImageF& depth) {
  FrameResult result;
  if (frames_++ == 0) {
    result.world_from_camera = pose_;
    return result;
  }
  if (model_stale_ || model_pose_.matrix() != pose_.matrix()) {
    if (!model_) model_.emplace();
    volume::raycast(volume_, camera_, pose_, options_.raycast, *model_);
    model_pose_ = pose_;
    model_stale_ = false;
    result.raycast_seconds = model_->seconds;
  }
  result.tracked = true;
  result.icp = tracker_.track(depth, camera_, *model_, camera_, model_pose_, pose_);
  if (result.icp.ok())
    pose_ = result.icp.world_from_camera;
  else
    ++lost_frames_;
  result.world_from_camera = pose_;
  return result;
}

FrameResult Reconstruction::place(const Rigid3f& world_from_camera) {
  ++frames_;
  pose_ = world_from_camera;
  FrameResult result;
  result.world_from_camera = pose_;
  return result;
}

volume::IntegrationSummary Reconstruction::integrate(const ImageF& depth, const Rigid3f& world_from_camera,
                                                     const volume::FrameAttributes& attributes) {
  model_stale_ = true;
  return volume_.integrate(depth, camera_, world_from_camera, attributes);
}

FrameResult Reconstruction::add_frame(const ImageF& depth, const std::optional<Rigid3f>& world_from_camera,
                                      const volume::FrameAttributes& attributes) {
  FrameResult result = world_from_camera ? place(*world_from_camera) : track(depth);
  if (!result.lost()) {
    result.integration = integrate(depth, result.world_from_camera, attributes);
    result.integrated = true;
  }
  return result;
}

}  // namespace intrinsic::tracking
