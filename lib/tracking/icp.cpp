#include "intrinsic/tracking/icp.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Cholesky>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "source_pyramid.hpp"

namespace intrinsic::tracking {
namespace {

// The model view the source points are projected into.
struct Model {
  const volume::RaycastResult& maps;
  const PinholeCamera& camera;
  Eigen::Matrix3f rotation;  // model camera from world
  Eigen::Vector3f translation;
};

enum class Pair { kUnmatched, kOutlier, kInlier };

struct Thresholds {
  float max_distance_squared;
  float min_normal_cosine;
};

// Pairs a source point with the model vertex at its projection into the model view: `point` in
// world coordinates, `in_model` the same point in the model camera's. `camera_normal` (source
// camera frame, turned to world by `rotation` only when the pair gets that far) may be null
// where the source has none: the pair is then judged by distance alone and can be an outlier but
// not an inlier.
Pair associate(const Model& model, const Thresholds& limits, const Eigen::Vector3f& point,
               const Eigen::Vector3f& in_model, const float* camera_normal, const Eigen::Matrix3f& rotation,
               Eigen::Vector3f& model_point, Eigen::Vector3f& model_normal) {
  if (in_model.z() <= 0.0f) return Pair::kUnmatched;
  const float inv_z = 1.0f / in_model.z();
  const float u = model.camera.fx * in_model.x() * inv_z + model.camera.cx + 0.5f;
  const float v = model.camera.fy * in_model.y() * inv_z + model.camera.cy + 0.5f;
  if (!(u >= 0.0f && v >= 0.0f && u < static_cast<float>(model.camera.width) &&
        v < static_cast<float>(model.camera.height)))
    return Pair::kUnmatched;
  const auto i = static_cast<std::size_t>(static_cast<int>(v)) * static_cast<std::size_t>(model.camera.width) +
                 static_cast<std::size_t>(static_cast<int>(u));
  if (model.maps.depth.data()[i] <= 0.0f) return Pair::kUnmatched;
  model_point = Eigen::Map<const Eigen::Vector3f>(model.maps.vertices.data() + 3 * i);
  model_normal = Eigen::Map<const Eigen::Vector3f>(model.maps.normals.data() + 3 * i);
  if ((point - model_point).squaredNorm() > limits.max_distance_squared) return Pair::kOutlier;
  if (!camera_normal) return Pair::kUnmatched;
  const Eigen::Vector3f normal = rotation * Eigen::Map<const Eigen::Vector3f>(camera_normal);
  if (normal.dot(model_normal) < limits.min_normal_cosine) return Pair::kOutlier;
  return Pair::kInlier;
}

// Normal equations of the point-to-plane residuals r = n_m . (T p - v_m) for the left
// increment T <- (exp(omega), upsilon) T, whose Jacobian is [(T p) x n_m, n_m].
struct System {
  std::array<double, 21> jtj{};  // upper triangle, row by row
  std::array<double, 6> jtr{};
  double squared_residuals = 0.0;
  std::int64_t inliers = 0, outliers = 0, unmatched = 0, valid = 0;

  System& operator+=(const System& o) {
    for (int k = 0; k < 21; ++k) jtj[k] += o.jtj[k];
    for (int k = 0; k < 6; ++k) jtr[k] += o.jtr[k];
    squared_residuals += o.squared_residuals;
    inliers += o.inliers;
    outliers += o.outliers;
    unmatched += o.unmatched;
    valid += o.valid;
    return *this;
  }
};

// One image row's inlier sums in single precision — the Jacobian padded to 8 entries so that
// the outer products vectorise — folded into a System after the row, so that single-precision
// rounding accumulates over one row's terms only. Without normal equations (statistics only)
// it sums just the residuals.
class RowSums {
 public:
  explicit RowSums(bool normal_equations) : normal_equations_(normal_equations) {}

  void add(const Eigen::Vector3f& point, const Eigen::Vector3f& model_point, const Eigen::Vector3f& model_normal) {
    const float r = model_normal.dot(point - model_point);
    squared_ += r * r;
    ++count_;
    if (!normal_equations_) return;
    Eigen::Matrix<float, 8, 1> j;
    j << point.cross(model_normal), model_normal, 0.0f, 0.0f;
    jtj_.noalias() += j * j.transpose();
    jtr_.noalias() += j * r;
  }

  void fold_into(System& system) {
    if (normal_equations_) {
      for (int a = 0, k = 0; a < 6; ++a) {
        for (int b = a; b < 6; ++b, ++k) system.jtj[k] += jtj_(a, b);
        system.jtr[a] += jtr_(a);
      }
      jtj_.setZero();
      jtr_.setZero();
    }
    system.squared_residuals += squared_;
    system.inliers += count_;
    squared_ = 0.0f;
    count_ = 0;
  }

 private:
  bool normal_equations_;
  Eigen::Matrix<float, 8, 8> jtj_ = Eigen::Matrix<float, 8, 8>::Zero();
  Eigen::Matrix<float, 8, 1> jtr_ = Eigen::Matrix<float, 8, 1>::Zero();
  float squared_ = 0.0f;
  std::int64_t count_ = 0;
};

// Associates every usable source pixel of a pyramid level at the pose (rotation, translation)
// and accumulates the inliers (their normal equations unless only the statistics are wanted);
// with a mask, marks the rejected pixels as foreground.
System accumulate(const detail::SourcePyramid& source, int level, const Model& model, const Thresholds& limits,
                  const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, bool normal_equations,
                  ImageU8* mask) {
  const ImageF& depth = source.depth(level);
  const PinholeCamera& camera = source.camera(level);
  const float inv_fx = 1.0f / camera.fx, inv_fy = 1.0f / camera.fy;
  const int width = depth.width();
  // Source camera to model camera in one step, beside source camera to world.
  const Eigen::Matrix3f model_rotation = model.rotation * rotation;
  const Eigen::Vector3f model_translation = model.rotation * translation + model.translation;
  return parallel_reduce(
      depth.height(), System{},
      [&](std::int64_t first, std::int64_t last) {
        System part;
        RowSums row_sums(normal_equations);
        Eigen::Vector3f model_point, model_normal;
        for (auto y = static_cast<int>(first); y < last; ++y) {
          const float* row = depth.row(y);
          for (int x = 0; x < width; ++x) {
            const float d = row[x];
            if (d <= 0.0f) continue;
            ++part.valid;
            const Eigen::Vector3f in_camera((static_cast<float>(x) - camera.cx) * inv_fx * d,
                                            (static_cast<float>(y) - camera.cy) * inv_fy * d, d);
            const Eigen::Vector3f point = rotation * in_camera + translation;
            const Eigen::Vector3f in_model = model_rotation * in_camera + model_translation;
            switch (associate(model, limits, point, in_model, source.normal(level, x, y), rotation, model_point,
                              model_normal)) {
              case Pair::kUnmatched:
                ++part.unmatched;
                break;
              case Pair::kOutlier:
                ++part.outliers;
                if (mask) (*mask)(x, y) = kForeground;
                break;
              case Pair::kInlier:
                row_sums.add(point, model_point, model_normal);
                break;
            }
          }
          row_sums.fold_into(part);
        }
        return part;
      },
      [](System a, const System& b) { return a += b; }, 8);
}

// Solves the normal equations; false when the solution is not finite.
bool solve(const System& system, Eigen::Matrix<double, 6, 1>& step) {
  Eigen::Matrix<double, 6, 6> a;
  for (int r = 0, k = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c, ++k) a(r, c) = a(c, r) = system.jtj[k];
  const Eigen::Map<const Eigen::Matrix<double, 6, 1>> b(system.jtr.data());
  // A tiny ridge keeps directions the scene does not constrain (a single plane) where they are.
  a.diagonal().array() += 1e-9 * a.trace() + 1e-12;
  step = -a.ldlt().solve(b);
  return step.allFinite();
}

Rigid3d apply_increment(const Eigen::Matrix<double, 6, 1>& step, const Rigid3d& pose) {
  return rigid_from_rotation_vector(step.head<3>(), step.tail<3>()) * pose;
}

}  // namespace

void IcpOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* what) {
    if (!ok) throw InvalidArgument(std::string("IcpOptions.") + field + " " + what);
  };
  check(!iterations.empty() && iterations.size() <= 8, "iterations", "must list 1..8 levels");
  for (const int n : iterations) check(n >= 0 && n <= 100, "iterations", "entries must be in 0..100");
  check(std::isfinite(max_distance) && max_distance > 0.0f, "max_distance", "must be positive");
  check(std::isfinite(max_normal_angle_deg) && max_normal_angle_deg > 0.0f && max_normal_angle_deg <= 180.0f,
        "max_normal_angle_deg", "must be in (0, 180]");
  check(std::isfinite(depth_min) && depth_min > 0.0f, "depth_min", "must be positive");
  check(std::isfinite(depth_max) && depth_max > depth_min, "depth_max", "must exceed depth_min");
  check(min_inliers >= 6, "min_inliers", "must be at least 6");
  check(std::isfinite(min_inlier_ratio) && min_inlier_ratio >= 0.0f && min_inlier_ratio <= 1.0f,
        "min_inlier_ratio", "must be in [0, 1]");
  check(std::isfinite(max_translation) && max_translation > 0.0f, "max_translation", "must be positive");
  check(std::isfinite(max_rotation_deg) && max_rotation_deg > 0.0f, "max_rotation_deg", "must be positive");
  check(convergence_rotation >= 0.0, "convergence_rotation", "must be >= 0");
  check(convergence_translation >= 0.0, "convergence_translation", "must be >= 0");
}

std::string to_string(TrackingStatus status) {
  switch (status) {
    case TrackingStatus::kOk:
      return "ok";
    case TrackingStatus::kTooFewInliers:
      return "too few inliers";
    case TrackingStatus::kLargeJump:
      return "large jump";
    case TrackingStatus::kDegenerate:
      return "degenerate";
  }
  return "unknown";
}

std::string IcpSummary::brief() const {
  char text[256];
  std::snprintf(text, sizeof text, "%s: %d iterations, %lld/%lld inliers (%.1f%%), %lld outliers, rms %.2f mm, %.1f ms",
                to_string(status).c_str(), iterations, static_cast<long long>(inliers),
                static_cast<long long>(valid_pixels), 100.0 * inlier_ratio, static_cast<long long>(outliers),
                1000.0 * rms_residual, milliseconds);
  return text;
}

struct IcpTracker::Buffers {
  detail::SourcePyramid source;
};

IcpTracker::IcpTracker(const IcpOptions& options) : options_(options), buffers_(std::make_unique<Buffers>()) {
  options_.validate();
}
IcpTracker::~IcpTracker() = default;
IcpTracker::IcpTracker(IcpTracker&&) noexcept = default;
IcpTracker& IcpTracker::operator=(IcpTracker&&) noexcept = default;

IcpSummary IcpTracker::track(const ImageF& depth, const PinholeCamera& camera, const volume::RaycastResult& model_maps,
                             const PinholeCamera& model_camera, const Rigid3f& model_world_from_camera,
                             const Rigid3f& initial_world_from_camera) {
  const auto start = std::chrono::steady_clock::now();
  camera.validate();
  model_camera.validate();
  require(depth.channels() == 1 && depth.same_size(camera.width, camera.height),
          "IcpTracker::track: depth must be a 1-channel image of the camera's size");
  require(model_maps.depth.same_size(model_camera.width, model_camera.height) &&
              model_maps.vertices.same_size(model_maps.depth) && model_maps.normals.same_size(model_maps.depth),
          "IcpTracker::track: the model maps must have the model camera's size");

  const Rigid3f model_from_world = model_world_from_camera.inverse();
  const Model model{model_maps, model_camera, model_from_world.linear(), model_from_world.translation()};
  const Thresholds limits{options_.max_distance * options_.max_distance,
                          std::cos(options_.max_normal_angle_deg * std::numbers::pi_v<float> / 180.0f)};
  detail::SourcePyramid& source = buffers_->source;
  source.build(depth, camera, static_cast<int>(options_.iterations.size()), options_.depth_min, options_.depth_max);

  IcpSummary summary;
  const Rigid3d initial = initial_world_from_camera.cast<double>();
  Rigid3d pose = initial;
  bool finite = true;
  for (int level = source.levels() - 1; level >= 0 && finite; --level) {
    for (int i = 0; i < options_.iterations[static_cast<std::size_t>(level)]; ++i) {
      const Rigid3f current = pose.cast<float>();
      const System system = accumulate(source, level, model, limits, current.linear(), current.translation(), true, nullptr);
      if (system.inliers < 6) break;
      Eigen::Matrix<double, 6, 1> step;
      ++summary.iterations;
      if (!solve(system, step)) {
        finite = false;
        break;
      }
      pose = apply_increment(step, pose);
      if (step.head<3>().norm() < options_.convergence_rotation &&
          step.tail<3>().norm() < options_.convergence_translation)
        break;
    }
  }

  // Statistics and foreground at the final estimate, on the finest level.
  const Rigid3f estimate = pose.cast<float>();
  summary.outlier_mask = ImageU8(depth.width(), depth.height(), 1, kBackground);
  const System final_system =
      accumulate(source, 0, model, limits, estimate.linear(), estimate.translation(), false, &summary.outlier_mask);
  summary.valid_pixels = final_system.valid;
  summary.inliers = final_system.inliers;
  summary.outliers = final_system.outliers;
  summary.unmatched = final_system.unmatched;
  summary.inlier_ratio =
      final_system.valid > 0 ? static_cast<float>(final_system.inliers) / static_cast<float>(final_system.valid) : 0.0f;
  summary.rms_residual =
      final_system.inliers > 0
          ? static_cast<float>(std::sqrt(final_system.squared_residuals / static_cast<double>(final_system.inliers)))
          : 0.0f;

  const Rigid3d motion = initial.inverse() * pose;
  if (!finite || !pose.matrix().allFinite())
    summary.status = TrackingStatus::kDegenerate;
  else if (summary.inliers < options_.min_inliers || summary.inlier_ratio < options_.min_inlier_ratio)
    summary.status = TrackingStatus::kTooFewInliers;
  else if (translation_norm(motion) > options_.max_translation ||
           rotation_angle(motion) > options_.max_rotation_deg * std::numbers::pi / 180.0)
    summary.status = TrackingStatus::kLargeJump;
  summary.world_from_camera = summary.ok() ? estimate : initial_world_from_camera;
  if (!summary.ok()) {
    // The foreground at the pose returned instead.
    summary.outlier_mask.fill(kBackground);
    accumulate(source, 0, model, limits, initial_world_from_camera.linear(), initial_world_from_camera.translation(),
               false, &summary.outlier_mask);
  }
  summary.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

IcpSummary track_icp(const ImageF& depth, const PinholeCamera& camera, const volume::RaycastResult& model,
                     const PinholeCamera& model_camera, const Rigid3f& model_world_from_camera,
                     const Rigid3f& initial_world_from_camera, const IcpOptions& options) {
  return IcpTracker(options).track(depth, camera, model, model_camera, model_world_from_camera,
                                   initial_world_from_camera);
}

}  // namespace intrinsic::tracking
