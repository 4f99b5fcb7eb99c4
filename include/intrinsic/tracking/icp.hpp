#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/volume/raycast.hpp"

namespace intrinsic::tracking {

struct IcpOptions {
  // Gauss-Newton iterations per pyramid level, finest level first (3 levels: 640x480, 320x240,
  // 160x120 for VGA input). A level stops early once an update moves less than the
  // convergence thresholds.
  std::vector<int> iterations = {2, 4, 8};
  // Correspondence pruning (the paper's Sect. 5.1): a pair farther apart than max_distance
  // (metres), or whose normals differ by more than max_normal_angle_deg, is an outlier; after
  // alignment the outliers of the input depth map are its foreground.
  float max_distance = 0.15f;
  float max_normal_angle_deg = 14.0f;
  // Source depth samples outside [depth_min, depth_max] are ignored.
  float depth_min = 0.1f;
  float depth_max = 4.0f;
  // Tracking is lost when fewer than min_inliers pairs, or fewer than min_inlier_ratio of the
  // valid source pixels, are inliers at the final pose, or when the result moved more than
  // max_translation (metres) / max_rotation_deg from the initial guess. The ratio is low because
  // a model fused from few noisy frames has noisy normals (docs/design-notes.md).
  std::int64_t min_inliers = 1000;
  float min_inlier_ratio = 0.05f;
  float max_translation = 0.2f;
  float max_rotation_deg = 20.0f;
  // A level ends when an update rotates less than this (radians) and moves less than this (m);
  // the coarse levels' updates settle near it (docs/design-notes.md).
  double convergence_rotation = 1e-4;
  double convergence_translation = 1e-4;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

enum class TrackingStatus {
  kOk,
  kTooFewInliers,  // little overlap with the model, or mostly foreground
  kLargeJump,      // the estimate moved implausibly far from the initial guess
  kDegenerate,     // the normal equations had no finite solution
};
std::string to_string(TrackingStatus status);

// Values of IcpSummary::outlier_mask.
inline constexpr std::uint8_t kBackground = 0;  // inlier, or no depth / no model point to compare
inline constexpr std::uint8_t kForeground = 1;  // correspondence rejected by the pruning rule

struct IcpSummary {
  TrackingStatus status = TrackingStatus::kOk;
  bool ok() const { return status == TrackingStatus::kOk; }
  std::string message;  // unless ok(): the numbers that decided the loss
  // The estimate; the initial guess again unless ok().
  Rigid3f world_from_camera = Rigid3f::Identity();
  int iterations = 0;  // over all levels
  // Finest-level pixel counts at the final estimate (before the loss decision).
  std::int64_t valid_pixels = 0;  // source pixels with depth in range
  std::int64_t inliers = 0;
  std::int64_t outliers = 0;      // rejected: distance or normal angle
  // Projecting where the model has no surface, or near the model but without a source normal
  // to compare (next to depth edges).
  std::int64_t unmatched = 0;
  float inlier_ratio = 0.0f;      // inliers / valid_pixels
  float rms_residual = 0.0f;      // point-to-plane, metres, over the inliers
  // kForeground where a source pixel's correspondence is rejected at the returned pose.
  ImageU8 outlier_mask;
  double seconds = 0.0;

  std::string brief() const;
};

// Projective point-to-plane ICP (Chen & Medioni; projective association as in KinectFusion),
// frame to model: the source depth map's points are moved by the estimate, projected into the
// model view and paired with the model's vertex there. Coarse to fine over a depth pyramid
// (2x2 means of consistent samples), Gauss-Newton on a 6-DoF left increment of
// world_from_camera solved with Eigen in double precision. The point-to-plane residual uses the
// model's normals; the source normals only serve the normal-angle test.
//
// `model` is a ray-cast of the volume from `model_world_from_camera` with `model_camera`
// (world vertices and normals). `depth` (metres, 0 = invalid) is seen by `camera`. The tracker
// keeps its pyramid buffers between calls; one tracker must not be used by two threads at once.
class IcpTracker {
 public:
  explicit IcpTracker(const IcpOptions& options = {});
  ~IcpTracker();
  IcpTracker(IcpTracker&&) noexcept;
  IcpTracker& operator=(IcpTracker&&) noexcept;

  const IcpOptions& options() const { return options_; }

  IcpSummary track(const ImageF& depth, const PinholeCamera& camera, const volume::RaycastResult& model,
                   const PinholeCamera& model_camera, const Rigid3f& model_world_from_camera,
                   const Rigid3f& initial_world_from_camera);

 private:
  struct Buffers;
  IcpOptions options_;
  std::unique_ptr<Buffers> buffers_;
};

// One call of a fresh IcpTracker.
IcpSummary track_icp(const ImageF& depth, const PinholeCamera& camera, const volume::RaycastResult& model,
                     const PinholeCamera& model_camera, const Rigid3f& model_world_from_camera,
                     const Rigid3f& initial_world_from_camera, const IcpOptions& options = {});

}  // namespace intrinsic::tracking
