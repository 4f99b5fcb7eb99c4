#include <array>
#include <cmath>

#include <Eigen/LU>

#include "intrinsic/core/error.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::io {
namespace {

constexpr std::array<const char*, 5> kModelNames = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV"};
constexpr std::array<int, 5> kParameterCounts = {3, 4, 4, 5, 8};

// Every supported model is OPENCV with some parameters tied or zero.
struct OpenCvParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0;
};

OpenCvParams unpack(const ColmapCamera& camera) {
  const std::vector<double>& p = camera.params;
  if (static_cast<int>(p.size()) != colmap_parameter_count(camera.model))
    throw InvalidArgument("ColmapCamera " + std::to_string(camera.id) + ": " + to_string(camera.model) + " has " +
                          std::to_string(colmap_parameter_count(camera.model)) + " parameters, found " +
                          std::to_string(p.size()));
  switch (camera.model) {
    case ColmapCameraModel::kSimplePinhole: return {p[0], p[0], p[1], p[2]};
    case ColmapCameraModel::kPinhole: return {p[0], p[1], p[2], p[3]};
    case ColmapCameraModel::kSimpleRadial: return {p[0], p[0], p[1], p[2], p[3]};
    case ColmapCameraModel::kRadial: return {p[0], p[0], p[1], p[2], p[3], p[4]};
    case ColmapCameraModel::kOpenCV: return {p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]};
  }
  throw InvalidArgument("ColmapCamera " + std::to_string(camera.id) + ": unknown model");
}

// Distorted normalised coordinates (u + du, v + dv) of (u, v) and their Jacobian.
Eigen::Vector2d distort(const OpenCvParams& k, const Eigen::Vector2d& uv, Eigen::Matrix2d* jacobian = nullptr) {
  const double u = uv.x(), v = uv.y();
  const double r2 = u * u + v * v;
  const double radial = k.k1 * r2 + k.k2 * r2 * r2;
  const Eigen::Vector2d out(u + u * radial + 2.0 * k.p1 * u * v + k.p2 * (r2 + 2.0 * u * u),
                            v + v * radial + 2.0 * k.p2 * u * v + k.p1 * (r2 + 2.0 * v * v));
  if (jacobian) {
    const double radial_slope = 2.0 * (k.k1 + 2.0 * k.k2 * r2);  // d radial / d(u^2 + v^2) times 2
    const double cross = u * v * radial_slope + 2.0 * k.p1 * u + 2.0 * k.p2 * v;
    *jacobian << 1.0 + radial + u * u * radial_slope + 2.0 * k.p1 * v + 6.0 * k.p2 * u, cross,  //
        cross, 1.0 + radial + v * v * radial_slope + 2.0 * k.p2 * u + 6.0 * k.p1 * v;
  }
  return out;
}

}  // namespace

std::string to_string(ColmapCameraModel model) {
  const auto index = static_cast<std::size_t>(model);
  return index < kModelNames.size() ? kModelNames[index] : "UNKNOWN";
}

std::optional<ColmapCameraModel> parse_colmap_camera_model(const std::string& name) {
  for (std::size_t i = 0; i < kModelNames.size(); ++i)
    if (name == kModelNames[i]) return static_cast<ColmapCameraModel>(i);
  return std::nullopt;
}

int colmap_parameter_count(ColmapCameraModel model) {
  const auto index = static_cast<std::size_t>(model);
  return index < kParameterCounts.size() ? kParameterCounts[index] : 0;
}

Eigen::Vector2d ColmapCamera::project(const Eigen::Vector3d& point_in_camera) const {
  const OpenCvParams k = unpack(*this);
  const Eigen::Vector2d distorted = distort(k, point_in_camera.head<2>() / point_in_camera.z());
  return {k.fx * distorted.x() + k.cx, k.fy * distorted.y() + k.cy};
}

Eigen::Vector3d ColmapCamera::unproject(const Eigen::Vector2d& pixel) const {
  const OpenCvParams k = unpack(*this);
  const Eigen::Vector2d target((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  Eigen::Vector2d uv = target;
  if (has_distortion()) {
    // Newton's method on distort(uv) = target, from the distorted point itself.
    constexpr int kMaxIterations = 100;
    for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
      Eigen::Matrix2d jacobian;
      const Eigen::Vector2d residual = distort(k, uv, &jacobian) - target;
      const double det = jacobian.determinant();
      if (!std::isfinite(det) || std::abs(det) < 1e-12) break;
      const Eigen::Vector2d step = jacobian.inverse() * residual;
      uv -= step;
      if (step.squaredNorm() < 1e-30 * (1.0 + uv.squaredNorm())) break;
    }
  }
  return {uv.x(), uv.y(), 1.0};
}

bool ColmapCamera::has_distortion() const {
  const OpenCvParams k = unpack(*this);
  return k.k1 != 0.0 || k.k2 != 0.0 || k.p1 != 0.0 || k.p2 != 0.0;
}

PinholeCamera ColmapCamera::pinhole() const {
  const OpenCvParams k = unpack(*this);
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = static_cast<float>(k.fx);
  camera.fy = static_cast<float>(k.fy);
  camera.cx = static_cast<float>(k.cx - kColmapPixelOffset);
  camera.cy = static_cast<float>(k.cy - kColmapPixelOffset);
  return camera;
}

ColmapCamera ColmapCamera::from_pinhole(std::uint32_t id, const PinholeCamera& camera) {
  ColmapCamera colmap;
  colmap.id = id;
  colmap.model = ColmapCameraModel::kPinhole;
  colmap.width = camera.width;
  colmap.height = camera.height;
  colmap.params = {camera.fx, camera.fy, camera.cx + kColmapPixelOffset, camera.cy + kColmapPixelOffset};
  return colmap;
}

}  // namespace intrinsic::io
