#include "intrinsic/core/camera.hpp"

#include <cmath>
#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic {

Eigen::Matrix3f PinholeCamera::matrix() const {
  Eigen::Matrix3f k;
  k << fx, 0.0f, cx, 0.0f, fy, cy, 0.0f, 0.0f, 1.0f;
  return k;
}

PinholeCamera PinholeCamera::resized(int new_width, int new_height) const {
  // Pixel edges map onto pixel edges: u' + 0.5 = (u + 0.5) * sx.
  const float sx = static_cast<float>(new_width) / static_cast<float>(width);
  const float sy = static_cast<float>(new_height) / static_cast<float>(height);
  PinholeCamera out = *this;
  out.width = new_width;
  out.height = new_height;
  out.fx = fx * sx;
  out.fy = fy * sy;
  out.cx = (cx + 0.5f) * sx - 0.5f;
  out.cy = (cy + 0.5f) * sy - 0.5f;
  return out;
}

void PinholeCamera::validate() const {
  auto check = [](bool ok, const char* field, double value) {
    if (!ok) throw InvalidArgument("PinholeCamera." + std::string(field) + " is invalid: " + std::to_string(value));
  };
  check(width > 0, "width", width);
  check(height > 0, "height", height);
  check(std::isfinite(fx) && fx > 0.0f, "fx", fx);
  check(std::isfinite(fy) && fy > 0.0f, "fy", fy);
  check(std::isfinite(cx), "cx", cx);
  check(std::isfinite(cy), "cy", cy);
}

}  // namespace intrinsic
