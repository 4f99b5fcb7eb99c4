#pragma once

// The marching-cubes triangulation of the 256 corner-sign cases of a cube, derived from the
// cube's faces rather than typed in (see cube_cases.cpp).

#include <array>
#include <cstdint>

namespace intrinsic::volume::detail {

// Cube corner c sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edge e runs from corner
// `corner` along `axis` (the corner's bit `axis` is 0): edges 0-3 along x, 4-7 along y, 8-11
// along z.
struct CubeEdge {
  int corner;
  int axis;
};
const std::array<CubeEdge, 12>& cube_edges();

// Bit c of a case index is set when corner c is inside (tsdf < 0). Triangles list edge
// indices, counter-clockwise seen from outside (the positive side).
struct CubeCase {
  int triangle_count = 0;
  std::array<std::uint8_t, 36> edges{};
};
const std::array<CubeCase, 256>& cube_cases();

}  // namespace intrinsic::volume::detail
