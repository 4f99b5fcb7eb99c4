#include "intrinsic/volume/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "intrinsic/core/parallel.hpp"
#include "support/analytic_scene.hpp"

namespace intrinsic::volume {
namespace {

struct EdgeCounts {
  std::int64_t boundary = 0;      // edges used by one triangle
  std::int64_t non_manifold = 0;  // edges used by more than two
  std::int64_t misoriented = 0;   // interior edges traversed the same way by both triangles
  std::int64_t edges = 0;
};

EdgeCounts count_edges(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, std::pair<int, int>> uses;  // undirected edge -> (forward, backward)
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      auto& use = uses[{std::min(a, b), std::max(a, b)}];
      (a < b ? use.first : use.second) += 1;
    }
  EdgeCounts counts;
  counts.edges = static_cast<std::int64_t>(uses.size());
  for (const auto& [edge, use] : uses) {
    const int total = use.first + use.second;
    if (total == 1) ++counts.boundary;
    if (total > 2) ++counts.non_manifold;
    if (total == 2 && use.first != 1) ++counts.misoriented;
  }
  return counts;
}

// A random field inside a 16^3 region whose outer layer is positive: the zero set is closed, and
// with random signs every one of the 256 cube cases occurs.
TEST(Mesh, RandomFieldGivesAClosedConsistentlyOrientedSurface) {
  TsdfVolume volume;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) volume.allocate_block({x, y, z});
  std::mt19937 random(3);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i) {
    const Eigen::Vector3i v = volume.voxel_coordinates(i);
    const bool outer = (v.array() == 0).any() || (v.array() == 15).any();
    volume.set_tsdf(i, outer ? 1.0f : value(random), 1);
  }
  std::set<int> cases;
  for (int z = 0; z < 15; ++z)
    for (int y = 0; y < 15; ++y)
      for (int x = 0; x < 15; ++x) {
        int index = 0;
        for (int c = 0; c < 8; ++c)
          if (volume.tsdf(volume.find_voxel({x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1)})) < 0.0f) index |= 1 << c;
        cases.insert(index);
      }
  EXPECT_EQ(cases.size(), 256u);
  const TriangleMesh mesh = extract_mesh(volume);
  ASSERT_GT(mesh.faces.size(), 1000u);
  const EdgeCounts counts = count_edges(mesh);
  EXPECT_EQ(counts.boundary, 0);
  EXPECT_EQ(counts.non_manifold, 0);
  EXPECT_EQ(counts.misoriented, 0);
  // One vertex per crossing edge: no two vertices coincide.
  std::set<std::tuple<float, float, float>> positions;
  for (const Eigen::Vector3f& p : mesh.positions) positions.insert({p.x(), p.y(), p.z()});
  EXPECT_EQ(positions.size(), mesh.positions.size());
}

TriangleMesh sphere_mesh(const Eigen::Vector3f& centre, float radius, int threads, const FrameAttributes& attributes = {}) {
  ScopedThreadCount scoped(threads);
  test::AnalyticScene scene;
  scene.add_sphere(centre, radius);
  const PinholeCamera camera = test::small_camera();
  TsdfVolume volume;
  // Eight views from the corners of a cube around the ball, and two from the poles.
  for (int c = 0; c < 10; ++c) {
    const Eigen::Vector3f direction = c < 8 ? Eigen::Vector3f((c & 1) ? 1.0f : -1.0f, (c & 2) ? 1.0f : -1.0f, (c & 4) ? 1.0f : -1.0f)
                                            : Eigen::Vector3f(0.1f, 0.0f, c == 8 ? 1.0f : -1.0f);
    const Eigen::Vector3f eye = centre + 1.0f * direction.normalized();
    const Rigid3f pose = test::look_at(eye, centre, c < 8 ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitY());
    volume.integrate(scene.render_depth(camera, pose), camera, pose, attributes);
  }
  return extract_mesh(volume);
}

TEST(Mesh, ClosedSphereHasNoBoundaryEdges) {
  const Eigen::Vector3f centre(0.05f, -0.1f, 0.3f);
  const float radius = 0.25f, voxel = 0.01f;
  const TriangleMesh mesh = sphere_mesh(centre, radius, 2);
  ASSERT_GT(mesh.faces.size(), 5000u);
  const EdgeCounts counts = count_edges(mesh);
  EXPECT_EQ(counts.boundary, 0);
  EXPECT_EQ(counts.non_manifold, 0);
  EXPECT_EQ(counts.misoriented, 0);
  // A sphere's Euler characteristic.
  EXPECT_EQ(static_cast<std::int64_t>(mesh.positions.size()) - counts.edges + static_cast<std::int64_t>(mesh.faces.size()), 2);
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  std::vector<float> distance_error, angle_error;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f radial = mesh.positions[i] - centre;
    distance_error.push_back(std::abs(radial.norm() - radius));
    angle_error.push_back(std::acos(std::clamp(mesh.normals[i].dot(radial.normalized()), -1.0f, 1.0f)) * 180.0f / 3.14159265f);
  }
  std::sort(distance_error.begin(), distance_error.end());
  std::sort(angle_error.begin(), angle_error.end());
  auto at = [](const std::vector<float>& sorted, double p) {
    return sorted[static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1))];
  };
  EXPECT_LT(at(distance_error, 0.5), 0.1f * voxel);
  EXPECT_LT(at(distance_error, 0.99), 0.5f * voxel);
  // The tail comes from voxels seen at grazing angles, whose projective distances overstate
  // the Euclidean one and pull the zero crossing.
  EXPECT_LT(at(distance_error, 1.0), 0.75f * voxel);
  EXPECT_LT(at(angle_error, 0.5), 6.0f);
  EXPECT_LT(at(angle_error, 1.0), 30.0f) << "normals point out of the ball";
}

TEST(Mesh, SameOutputForAnyThreadCount) {
  const TriangleMesh one = sphere_mesh({0.0f, 0.0f, 0.0f}, 0.2f, 1), two = sphere_mesh({0.0f, 0.0f, 0.0f}, 0.2f, 2);
  ASSERT_EQ(one.positions.size(), two.positions.size());
  ASSERT_EQ(one.faces.size(), two.faces.size());
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_EQ(one.faces, two.faces);
}

TEST(Mesh, CarriesAttributesIntoThePly) {
  const PinholeCamera camera = test::small_camera();
  ImageF reflectance(camera.width, camera.height, 3);
  for (std::size_t i = 0; i < reflectance.pixel_count(); ++i) {
    reflectance.data()[3 * i] = std::log(0.5f);
    reflectance.data()[3 * i + 1] = std::log(0.25f);
    reflectance.data()[3 * i + 2] = std::log(0.125f);
  }
  ImageU8 strokes(camera.width, camera.height, 1, 4);
  const TriangleMesh mesh = sphere_mesh({0.0f, 0.0f, 0.0f}, 0.2f, 2, {&reflectance, &strokes});
  ASSERT_EQ(mesh.log_reflectance.size(), mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    ASSERT_GT(mesh.reflectance_weight[i], 0.0f);
    ASSERT_LT((mesh.log_reflectance[i] - Eigen::Vector3f(std::log(0.5f), std::log(0.25f), std::log(0.125f))).norm(), 1e-5f);
    ASSERT_EQ(mesh.stroke_id[i], 4);
  }
  const io::PlyMesh ply = to_ply(mesh);
  EXPECT_EQ(ply.positions.size(), mesh.positions.size());
  EXPECT_EQ(ply.faces.size(), mesh.faces.size());
  ASSERT_EQ(ply.colors.size(), mesh.positions.size());
  EXPECT_EQ(ply.colors[0], io::Color8(188, 137, 99));  // sRGB of 0.5, 0.25, 0.125
  ASSERT_EQ(ply.vertex_properties.size(), 8u);
  EXPECT_EQ(ply.vertex_properties[0].first, "albedo_r");
  EXPECT_NEAR(ply.vertex_properties[0].second[0], 0.5f, 1e-5f);
  EXPECT_EQ(ply.vertex_properties[2].first, "albedo_b");
  EXPECT_NEAR(ply.vertex_properties[2].second[0], 0.125f, 1e-5f);
  EXPECT_EQ(ply.vertex_properties[7].first, "stroke_id");
  EXPECT_EQ(ply.vertex_properties[7].second[0], 4.0f);
}

TEST(Mesh, EmptyVolumeGivesAnEmptyMesh) {
  const TriangleMesh mesh = extract_mesh(TsdfVolume{});
  EXPECT_TRUE(mesh.positions.empty());
  EXPECT_TRUE(mesh.faces.empty());
  EXPECT_THROW(extract_mesh(TsdfVolume{}, MeshOptions{.min_weight = 0}), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::volume
