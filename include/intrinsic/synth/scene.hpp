#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/synth/albedo.hpp"
#include "intrinsic/synth/geometry.hpp"

namespace intrinsic::synth {

struct Material {
  std::string name;
  Albedo albedo;
};

struct Object {
  std::string name;
  Shape shape;
  int material = 0;  // index into Scene::materials()
};

// The nearest surface along a ray.
struct Hit {
  float t = kInfinity;  // distance along the (unit) ray direction, metres
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // world frame, facing the ray origin
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();       // the object's surface coordinates
  int object = -1;                                    // index into Scene::objects()
  int material = -1;                                  // index into Scene::materials()
};

// A static set of Lambertian objects with procedural albedo, searched through a bounding-volume
// hierarchy (rebuilt on every add; scenes hold tens to hundreds of objects). Read-only use from
// several threads is safe.
class Scene {
 public:
  // Each returns the new index. Throws InvalidArgument for an invalid shape, albedo or material
  // index.
  int add_material(std::string name, Albedo albedo);
  int add_object(std::string name, Shape shape, int material);
  // An object with a material of its own, of the same name.
  int add(std::string name, Shape shape, Albedo albedo);

  const std::vector<Object>& objects() const { return objects_; }
  const std::vector<Material>& materials() const { return materials_; }
  std::optional<int> find_object(const std::string& name) const;

  // The nearest hit with t in (t_min, t_max); coincident surfaces tie to the lower object index.
  std::optional<Hit> trace(const Ray& ray, float t_min = 0.0f, float t_max = kInfinity) const;
  // Whether any surface lies along the ray with t in (t_min, t_max).
  bool occluded(const Ray& ray, float t_min, float t_max) const;
  Eigen::Vector3f albedo(const Hit& hit) const;

  // For bundles of shadow rays that all run inside `region` (one surface point to the samples of
  // one area light): the objects whose bounds overlap the region (unbounded planes always), the
  // only ones that can block such a ray. Writes up to out.size() indices and returns how many
  // qualify (more than out.size(): the caller falls back to occluded()).
  std::size_t objects_overlapping(const Aabb& region, std::span<int> out) const;
  // occluded(), searching only `objects`; the same answer when they include every object that
  // can meet the ray.
  bool occluded_by(std::span<const int> objects, const Ray& ray, float t_min, float t_max) const;

  // The bounds of the bounded objects (unbounded planes left out).
  Aabb bounds() const;

 private:
  struct Node {
    std::array<float, 6> bounds;  // lower corner x, y, z, then upper corner x, y, z
    int first = 0;  // leaf: first index into order_; inner: index of the left child
    int count = 0;  // leaf: number of objects (> 0); inner: 0
    int right = 0;  // inner: index of the right child
    int axis = 0;   // inner: split axis, to visit the nearer child first
  };
  void rebuild();
  int build(int begin, int end, int depth);
  void sort_by_centre(int begin, int end, int axis);
  template <bool kAnyHit>
  bool traverse(const Ray& ray, float t_min, float& t_max, Hit* hit) const;
  bool test_object(int index, const Ray& ray, float t_min, float& t_max, Hit* hit) const;

  std::vector<Material> materials_;
  std::vector<Object> objects_;
  std::vector<Aabb> object_bounds_;
  std::vector<std::array<float, 6>> object_slabs_;  // object_bounds_ in Node::bounds' layout
  std::vector<int> unbounded_;  // objects tested by every ray
  std::vector<int> order_;      // bounded objects, in leaf order
  std::vector<Node> nodes_;
};

}  // namespace intrinsic::synth
