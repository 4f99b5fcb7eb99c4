#include "intrinsic/tracking/icp.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include <Eigen/Cholesky>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"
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

struct Thresholds {
  float max_distance_squared;
  float min_normal_cosine;
};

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

// Everything accumulate() needs for one pass over a pyramid level.
struct Pass {
  const detail::SourcePyramid& source;
  int level;
  const Model& model;
  const Thresholds& limits;
  Eigen::Matrix3f rotation;  // world from source camera
  Eigen::Vector3f translation;
  Eigen::Matrix3f model_rotation;  // model camera from source camera
  Eigen::Vector3f model_translation;
  bool normal_equations;
  ImageU8* mask;
};

// accumulate() over rows [first_row, last_row), N pixels at a time. A source point is paired
// with the model vertex at its projection into the model view: unmatched where it has none
// (behind the model camera, outside its image, no surface there), an outlier farther than
// max_distance from the vertex or, when the source has a normal there, at an angle to the
// model normal above the limit; an inlier when it passes both tests, and unmatched where the
// source has no normal to test. The model's maps and the source normals are loaded lane by
// lane, the rest is vector arithmetic; each lane keeps its own single-precision sums of the
// inliers' normal equations (the 21 entries of the upper triangle, the 6 of the right-hand
// side, the squared residuals), folded into the double-precision System after each row, so
// that single-precision rounding accumulates over one row's terms only.
template <int N>
[[gnu::always_inline]] inline System accumulate_rows(const Pass& pass, std::int64_t first_row, std::int64_t last_row) {
  using Floats = typename intrinsic::detail::Lanes<N>::Floats;
  using Ints = typename intrinsic::detail::Lanes<N>::Ints;
  const ImageF& depth = pass.source.depth(pass.level);
  const PinholeCamera& camera = pass.source.camera(pass.level);
  const PinholeCamera& model_camera = pass.model.camera;
  const volume::RaycastResult& maps = pass.model.maps;
  const Eigen::Matrix3f& r = pass.rotation;
  const Eigen::Vector3f& t = pass.translation;
  const Eigen::Matrix3f& mr = pass.model_rotation;
  const Eigen::Vector3f& mt = pass.model_translation;
  const float inv_fx = 1.0f / camera.fx, inv_fy = 1.0f / camera.fy;
  const int width = depth.width();
  Floats lane_x;
  intrinsic::detail::lane_indices(lane_x);
  System part;
  std::array<Floats, 21> jtj{};
  std::array<Floats, 6> jtr{};
  Floats squared{};
  Ints inliers{}, outliers{}, unmatched{}, valid{};
  for (auto y = static_cast<int>(first_row); y < last_row; ++y) {
    const float* row = depth.row(y);
    const float cy = (static_cast<float>(y) - camera.cy) * inv_fy;
    for (int x = 0; x < width; x += N) {
      const int count = std::min(N, width - x);
      Floats d{};  // 0, no sample, past the row's end
      std::memcpy(&d, row + x, static_cast<std::size_t>(count) * sizeof(float));
      const Ints sampled = d > 0.0f;
      // The source point in the source camera, in the world and in the model camera.
      const Floats px = (lane_x + static_cast<float>(x) - camera.cx) * inv_fx * d, py = cy * d, pz = d;
      const Floats wx = r(0, 0) * px + r(0, 1) * py + r(0, 2) * pz + t.x();
      const Floats wy = r(1, 0) * px + r(1, 1) * py + r(1, 2) * pz + t.y();
      const Floats wz = r(2, 0) * px + r(2, 1) * py + r(2, 2) * pz + t.z();
      const Floats mx = mr(0, 0) * px + mr(0, 1) * py + mr(0, 2) * pz + mt.x();
      const Floats my = mr(1, 0) * px + mr(1, 1) * py + mr(1, 2) * pz + mt.y();
      const Floats mz = mr(2, 0) * px + mr(2, 1) * py + mr(2, 2) * pz + mt.z();
      // Its projection into the model view, pixel 0 where it has none.
      const Floats inv_z = 1.0f / mz;
      const Floats u = model_camera.fx * mx * inv_z + model_camera.cx + 0.5f;
      const Floats v = model_camera.fy * my * inv_z + model_camera.cy + 0.5f;
      const Ints in_view = sampled & (mz > 0.0f) & (u >= 0.0f) & (v >= 0.0f) &
                           (u < static_cast<float>(model_camera.width)) & (v < static_cast<float>(model_camera.height));
      const Floats u_in = in_view ? u : Floats{}, v_in = in_view ? v : Floats{};  // converted only where finite
      const Ints pixel = __builtin_convertvector(v_in, Ints) * model_camera.width + __builtin_convertvector(u_in, Ints);
      // The model's vertex and normal there, and the source normal (turned to the world below).
      Floats model_depth, vx, vy, vz, nx, ny, nz, sx{}, sy{}, sz{};
      Ints has_normal{};
      for (int k = 0; k < N; ++k) {
        const auto i = static_cast<std::size_t>(pixel[k]);
        model_depth[k] = maps.depth.data()[i];
        const float* vertex = maps.vertices.data() + 3 * i;
        const float* normal = maps.normals.data() + 3 * i;
        vx[k] = vertex[0];
        vy[k] = vertex[1];
        vz[k] = vertex[2];
        nx[k] = normal[0];
        ny[k] = normal[1];
        nz[k] = normal[2];
        if (!(in_view[k] && k < count)) continue;
        if (const float* source_normal = pass.source.normal(pass.level, x + k, y)) {
          has_normal[k] = -1;
          sx[k] = source_normal[0];
          sy[k] = source_normal[1];
          sz[k] = source_normal[2];
        }
      }
      const Ints matched = in_view & (model_depth > 0.0f);
      const Floats dx = wx - vx, dy = wy - vy, dz = wz - vz;
      const Ints near = ~(dx * dx + dy * dy + dz * dz > pass.limits.max_distance_squared);
      const Floats cosine = (r(0, 0) * sx + r(0, 1) * sy + r(0, 2) * sz) * nx +
                            (r(1, 0) * sx + r(1, 1) * sy + r(1, 2) * sz) * ny +
                            (r(2, 0) * sx + r(2, 1) * sy + r(2, 2) * sz) * nz;
      const Ints aligned = ~(cosine < pass.limits.min_normal_cosine);
      const Ints inlier = matched & near & has_normal & aligned;
      const Ints outlier = matched & (~near | (has_normal & ~aligned));
      valid -= sampled;
      inliers -= inlier;
      outliers -= outlier;
      unmatched -= sampled & ~inlier & ~outlier;
      if (pass.mask)
        for (int k = 0; k < count; ++k)
          if (outlier[k]) (*pass.mask)(x + k, y) = kForeground;
      // The inliers' residuals r = n . (p - v) and Jacobians [p x n, n].
      const Floats residual = inlier ? nx * dx + ny * dy + nz * dz : Floats{};
      squared += residual * residual;
      if (!pass.normal_equations) continue;
      const Floats zero{};
      const std::array<Floats, 6> j = {inlier ? wy * nz - wz * ny : zero, inlier ? wz * nx - wx * nz : zero,
                                       inlier ? wx * ny - wy * nx : zero, inlier ? nx : zero,
                                       inlier ? ny : zero,               inlier ? nz : zero};
      for (int a = 0, e = 0; a < 6; ++a) {
        for (int b = a; b < 6; ++b, ++e) jtj[static_cast<std::size_t>(e)] += j[a] * j[b];
        jtr[static_cast<std::size_t>(a)] += j[a] * residual;
      }
    }
    // Fold the row's sums.
    for (int k = 0; k < N; ++k) {
      for (std::size_t e = 0; e < jtj.size(); ++e) part.jtj[e] += jtj[e][k];
      for (std::size_t e = 0; e < jtr.size(); ++e) part.jtr[e] += jtr[e][k];
      part.squared_residuals += squared[k];
    }
    jtj.fill(Floats{});
    jtr.fill(Floats{});
    squared = Floats{};
  }
  for (int k = 0; k < N; ++k) {
    part.inliers += inliers[k];
    part.outliers += outliers[k];
    part.unmatched += unmatched[k];
    part.valid += valid[k];
  }
  return part;
}

System accumulate_rows_baseline(const Pass& pass, std::int64_t first_row, std::int64_t last_row) {
  return accumulate_rows<4>(pass, first_row, last_row);
}
INTRINSIC_TARGET_AVX2 System accumulate_rows_avx2(const Pass& pass, std::int64_t first_row, std::int64_t last_row) {
  return accumulate_rows<8>(pass, first_row, last_row);
}

// Associates every usable source pixel of a pyramid level at the pose (rotation, translation)
// and accumulates the inliers (their normal equations unless only the statistics are wanted);
// with a mask, marks the rejected pixels as foreground.
System accumulate(const detail::SourcePyramid& source, int level, const Model& model, const Thresholds& limits,
                  const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, bool normal_equations,
                  ImageU8* mask) {
  // Source camera to model camera in one step, beside source camera to world.
  const Pass pass{source,   level, model, limits, rotation, translation, model.rotation * rotation,
                  model.rotation * translation + model.translation, normal_equations, mask};
  const auto rows = intrinsic::detail::use_avx2() ? &accumulate_rows_avx2 : &accumulate_rows_baseline;
  return parallel_reduce(
      source.depth(level).height(), System{},
      [&](std::int64_t first, std::int64_t last) { return rows(pass, first, last); },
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
                1000.0 * rms_residual, 1000.0 * seconds);
  return message.empty() ? std::string(text) : std::string(text) + " (" + message + ")";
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
  const double moved = translation_norm(motion);
  const double turned_deg = rotation_angle(motion) * 180.0 / std::numbers::pi;
  char why[160] = "";
  if (!finite || !pose.matrix().allFinite()) {
    summary.status = TrackingStatus::kDegenerate;
    std::snprintf(why, sizeof why, "the normal equations had no finite solution after %d iterations",
                  summary.iterations);
  } else if (summary.inliers < options_.min_inliers || summary.inlier_ratio < options_.min_inlier_ratio) {
    summary.status = TrackingStatus::kTooFewInliers;
    std::snprintf(why, sizeof why, "%lld inliers (%.1f%% of %lld), below min_inliers %lld or min_inlier_ratio %.1f%%",
                  static_cast<long long>(summary.inliers), 100.0 * summary.inlier_ratio,
                  static_cast<long long>(summary.valid_pixels), static_cast<long long>(options_.min_inliers),
                  100.0 * options_.min_inlier_ratio);
  } else if (moved > options_.max_translation || turned_deg > options_.max_rotation_deg) {
    summary.status = TrackingStatus::kLargeJump;
    std::snprintf(why, sizeof why, "moved %.3f m and %.1f deg from the initial guess (limits %.3f m, %.1f deg)", moved,
                  turned_deg, static_cast<double>(options_.max_translation),
                  static_cast<double>(options_.max_rotation_deg));
  }
  summary.message = why;
  summary.world_from_camera = summary.ok() ? estimate : initial_world_from_camera;
  if (!summary.ok()) {
    // The foreground at the pose returned instead.
    summary.outlier_mask.fill(kBackground);
    accumulate(source, 0, model, limits, initial_world_from_camera.linear(), initial_world_from_camera.translation(),
               false, &summary.outlier_mask);
  }
  summary.seconds = seconds_since(start);
  return summary;
}

IcpSummary track_icp(const ImageF& depth, const PinholeCamera& camera, const volume::RaycastResult& model,
                     const PinholeCamera& model_camera, const Rigid3f& model_world_from_camera,
                     const Rigid3f& initial_world_from_camera, const IcpOptions& options) {
  return IcpTracker(options).track(depth, camera, model, model_camera, model_world_from_camera,
                                   initial_world_from_camera);
}

}  // namespace intrinsic::tracking
