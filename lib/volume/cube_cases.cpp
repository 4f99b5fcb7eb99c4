#include "cube_cases.hpp"

#include <stdexcept>
#include <utility>

namespace intrinsic::volume::detail {
namespace {

std::array<CubeEdge, 12> make_edges() {
  std::array<CubeEdge, 12> edges{};
  int e = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int corner = 0; corner < 8; ++corner)
      if (((corner >> axis) & 1) == 0) edges[e++] = {corner, axis};
  return edges;
}

int edge_between(int a, int b) {
  const int low = a < b ? a : b;
  const int axis = (a ^ b) == 1 ? 0 : (a ^ b) == 2 ? 1 : 2;
  const auto& edges = cube_edges();
  for (int e = 0; e < 12; ++e)
    if (edges[e].corner == low && edges[e].axis == axis) return e;
  return -1;
}

// The four corners of face (axis, side) in counter-clockwise order seen from outside the cube.
std::array<int, 4> face_corners(int axis, int side) {
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;  // b x c = axis
  std::array<int, 4> corners{};
  static constexpr int kCycle[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // CCW seen from +axis
  for (int k = 0; k < 4; ++k)
    corners[k] = (side << axis) | (kCycle[k][0] << b) | (kCycle[k][1] << c);
  if (side == 0) std::swap(corners[1], corners[3]);  // seen from -axis the cycle reverses
  return corners;
}

// True when cube edges a and b lie on a common face of the cube.
bool share_a_face(int a, int b) {
  const CubeEdge& ea = cube_edges()[a];
  const CubeEdge& eb = cube_edges()[b];
  for (int axis = 0; axis < 3; ++axis)
    if (axis != ea.axis && axis != eb.axis && ((ea.corner >> axis) & 1) == ((eb.corner >> axis) & 1)) return true;
  return false;
}

// Triangulates the polygon loop[first..last] (cyclic, the closing edge last -> first) without a
// diagonal between two vertices on one cube face: such a diagonal would lie in the face and be
// shared with the neighbouring cube, making the mesh non-manifold. Returns false if impossible.
bool triangulate(const std::array<int, 12>& loop, int first, int last, CubeCase& out) {
  if (last - first < 2) return true;
  auto allowed = [&](int i, int j) {  // i < j; polygon sides are always allowed
    return j == i + 1 || (i == first && j == last) || !share_a_face(loop[i], loop[j]);
  };
  // Some triangle (first, k, last) contains the closing side.
  for (int k = first + 1; k < last; ++k) {
    if (!allowed(first, k) || !allowed(k, last)) continue;
    CubeCase attempt = out;
    const auto t = 3 * attempt.triangle_count++;
    attempt.edges[t] = static_cast<std::uint8_t>(loop[first]);
    attempt.edges[t + 1] = static_cast<std::uint8_t>(loop[k]);
    attempt.edges[t + 2] = static_cast<std::uint8_t>(loop[last]);
    if (triangulate(loop, first, k, attempt) && triangulate(loop, k, last, attempt)) {
      out = attempt;
      return true;
    }
  }
  return false;
}

// Each face contributes directed segments between the crossings on its boundary: walking the
// face counter-clockwise (seen from outside), a segment starts at each + to - crossing and ends
// at the next crossing. The positive side then lies to the segment's left, which orients the
// surface towards it, and where the face has four crossings its two negative corners are cut
// off separately. A crossing edge starts a segment in one of its two faces and ends one in the
// other, so the segments chain into closed loops: one polygon each, triangulated.
CubeCase make_case(int index) {
  auto inside = [index](int corner) { return ((index >> corner) & 1) != 0; };
  std::array<int, 12> next{};
  next.fill(-1);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const auto q = face_corners(axis, side);
      auto crosses = [&](int k) { return inside(q[k % 4]) != inside(q[(k + 1) % 4]); };
      for (int k = 0; k < 4; ++k) {
        if (!crosses(k) || inside(q[k])) continue;  // not a + to - crossing
        int end = k + 1;
        while (!crosses(end)) ++end;
        next[edge_between(q[k], q[(k + 1) % 4])] = edge_between(q[end % 4], q[(end + 1) % 4]);
      }
    }
  CubeCase out;
  std::array<bool, 12> used{};
  for (int start = 0; start < 12; ++start) {
    if (next[start] < 0 || used[start]) continue;
    std::array<int, 12> loop{};
    int size = 0;
    for (int e = start; !used[e]; e = next[e]) {
      used[e] = true;
      loop[size++] = e;
    }
    // Vertex order along the loop, and hence the triangles' orientation, is kept.
    if (!triangulate(loop, 0, size - 1, out)) throw std::logic_error("cube case without a manifold triangulation");
  }
  return out;
}

std::array<CubeCase, 256> make_cases() {
  std::array<CubeCase, 256> cases{};
  for (int i = 0; i < 256; ++i) cases[i] = make_case(i);
  return cases;
}

}  // namespace

const std::array<CubeEdge, 12>& cube_edges() {
  static const std::array<CubeEdge, 12> edges = make_edges();
  return edges;
}

const std::array<CubeCase, 256>& cube_cases() {
  static const std::array<CubeCase, 256> cases = make_cases();
  return cases;
}

}  // namespace intrinsic::volume::detail
