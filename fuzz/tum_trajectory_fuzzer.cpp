// read_tum_trajectory on arbitrary bytes ("timestamp tx ty tz qx qy qz qw" lines).

#include <cmath>

#include "fuzz_support.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::input_file("groundtruth.txt", data, size);
  const auto poses = fuzz::parse([&] { return io::read_tum_trajectory(path); });
  if (!poses) return 0;
  for (const TumPose& pose : *poses) {
    fuzz::check(std::isfinite(pose.timestamp) && pose.translation.allFinite(), "a pose is not finite");
    fuzz::check(std::abs(pose.rotation.norm() - 1.0) < 1e-9, "a pose's quaternion is not normalised");
  }
  return 0;
}
