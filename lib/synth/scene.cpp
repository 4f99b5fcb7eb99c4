#include "intrinsic/synth/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

// Deeper subtrees become leaves, so the traversal stack (at most one entry per level, plus one)
// cannot overflow.
constexpr int kMaxDepth = 64;

using Slabs = std::array<float, 6>;

Slabs to_slabs(const Aabb& b) { return {b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z()}; }

bool overlaps(const Slabs& b, const Aabb& region) {
  return b[0] <= region.max.x() && b[3] >= region.min.x() && b[1] <= region.max.y() && b[4] >= region.min.y() &&
         b[2] <= region.max.z() && b[5] >= region.min.z();
}

// The slab test of Williams et al. (2005) for one ray against many boxes: the sign of each
// direction component picks the near and far face. A zero component gets a huge finite inverse
// instead of inf, so that no 0 * inf NaN can arise; boxes are padded, so the rounding of
// bound * inverse - origin * inverse cannot drop a box that the ray meets.
class SlabTest {
 public:
  explicit SlabTest(const Ray& ray) {
    for (std::size_t i = 0; i < 3; ++i) {
      const float d = ray.direction[static_cast<int>(i)];
      inverse_[i] = 1.0f / (d != 0.0f ? d : 1e-30f);
      scaled_origin_[i] = ray.origin[static_cast<int>(i)] * inverse_[i];
      near_face_[i] = inverse_[i] < 0.0f ? 3 + i : i;
      far_face_[i] = inverse_[i] < 0.0f ? i : 3 + i;
    }
  }

  bool hits(const Slabs& b, float t_min, float t_max) const {
    // Unrolled by hand: the compiler keeps a loop over the axes rolled.
    const float nx = slab(b, near_face_[0], 0), ny = slab(b, near_face_[1], 1), nz = slab(b, near_face_[2], 2);
    const float fx = slab(b, far_face_[0], 0), fy = slab(b, far_face_[1], 1), fz = slab(b, far_face_[2], 2);
    return std::max(std::max(nx, ny), std::max(nz, t_min)) <= std::min(std::min(fx, fy), std::min(fz, t_max));
  }

 private:
  float slab(const Slabs& b, std::size_t face, std::size_t axis) const {
    return b[face] * inverse_[axis] - scaled_origin_[axis];
  }

  float inverse_[3], scaled_origin_[3];
  std::size_t near_face_[3], far_face_[3];
};

float surface_area(const Aabb& box) {
  const Eigen::Vector3f d = box.max - box.min;
  return 2.0f * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
}

}  // namespace

int Scene::add_material(std::string name, Albedo albedo) {
  validate(albedo);
  materials_.push_back({std::move(name), std::move(albedo)});
  return static_cast<int>(materials_.size()) - 1;
}

int Scene::add_object(std::string name, Shape shape, int material) {
  require(material >= 0 && material < static_cast<int>(materials_.size()),
          "Scene::add_object: material index " + std::to_string(material) + " of object '" + name + "' is out of range");
  validate(shape);
  objects_.push_back({std::move(name), std::move(shape), material});
  rebuild();
  return static_cast<int>(objects_.size()) - 1;
}

int Scene::add(std::string name, Shape shape, Albedo albedo) {
  const int material = add_material(name, std::move(albedo));
  return add_object(std::move(name), std::move(shape), material);
}

std::optional<int> Scene::find_object(const std::string& name) const {
  for (std::size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

Aabb Scene::bounds() const {
  Aabb out;
  for (const int i : order_) out.extend(object_bounds_[static_cast<std::size_t>(i)]);
  return out;
}

void Scene::rebuild() {
  object_bounds_.clear();
  object_slabs_.clear();
  unbounded_.clear();
  order_.clear();
  nodes_.clear();
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    object_bounds_.push_back(synth::bounds(objects_[i].shape));
    object_slabs_.push_back(to_slabs(object_bounds_.back()));
    (object_bounds_.back().is_finite() ? order_ : unbounded_).push_back(static_cast<int>(i));
  }
  if (!order_.empty()) build(0, static_cast<int>(order_.size()), 0);
}

// Surface-area-heuristic split (MacDonald and Booth 1990), searched exactly over the objects
// sorted by centroid on each axis: the few large objects (floor, walls, ground) end up near the
// root, so that rays rarely open the nodes of the small ones. Ties are broken by index, so the
// tree depends on the scene alone.
int Scene::build(int begin, int end, int depth) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  auto bounds_of = [&](int k) -> const Aabb& { return object_bounds_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])]; };
  Aabb box;
  for (int i = begin; i < end; ++i) box.extend(bounds_of(i));
  nodes_[static_cast<std::size_t>(index)].bounds = to_slabs(box);
  const int count = end - begin;

  // Cost in units of one object test; a node visit costs about one box test.
  constexpr float kTraversal = 1.0f;
  float best_cost = static_cast<float>(count);
  int best_axis = -1, best_split = 0;
  std::vector<float> right_area(static_cast<std::size_t>(count));
  const float parent_area = surface_area(box);
  for (int axis = 0; axis < 3 && count > 1; ++axis) {
    sort_by_centre(begin, end, axis);
    Aabb right;
    for (int i = count - 1; i > 0; --i) {
      right.extend(bounds_of(begin + i));
      right_area[static_cast<std::size_t>(i)] = surface_area(right);
    }
    Aabb left;
    for (int i = 1; i < count; ++i) {
      left.extend(bounds_of(begin + i - 1));
      const float cost = kTraversal + (surface_area(left) * static_cast<float>(i) +
                                       right_area[static_cast<std::size_t>(i)] * static_cast<float>(count - i)) /
                                          parent_area;
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = i;
      }
    }
  }
  if (best_axis < 0 || depth >= kMaxDepth - 2) {
    nodes_[static_cast<std::size_t>(index)].first = begin;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  sort_by_centre(begin, end, best_axis);
  const int left = build(begin, begin + best_split, depth + 1);
  const int right = build(begin + best_split, end, depth + 1);
  Node& node = nodes_[static_cast<std::size_t>(index)];
  node.first = left;
  node.right = right;
  node.axis = best_axis;
  return index;
}

void Scene::sort_by_centre(int begin, int end, int axis) {
  std::sort(order_.begin() + begin, order_.begin() + end, [&](int a, int b) {
    const float ca = object_bounds_[static_cast<std::size_t>(a)].centre()[axis];
    const float cb = object_bounds_[static_cast<std::size_t>(b)].centre()[axis];
    return ca < cb || (ca == cb && a < b);
  });
}

bool Scene::test_object(int index, const Ray& ray, float t_min, float& t_max, Hit* hit) const {
  const Object& object = objects_[static_cast<std::size_t>(index)];
  // Coincident surfaces (a box standing on the floor, seen from inside) tie; the lower index
  // wins, whatever order the hierarchy visits them in.
  const bool wins_ties = hit && hit->object >= 0 && index < hit->object;
  const auto shape_hit = intersect(object.shape, ray, t_min, wins_ties ? std::nextafter(t_max, kInfinity) : t_max);
  if (!shape_hit) return false;
  t_max = shape_hit->t;
  if (hit) {
    hit->t = shape_hit->t;
    hit->normal = shape_hit->normal;
    hit->uv = shape_hit->uv;
    hit->object = index;
    hit->material = object.material;
  }
  return true;
}

template <bool kAnyHit>
bool Scene::traverse(const Ray& ray, float t_min, float& t_max, Hit* hit) const {
  bool found = false;
  for (const int i : unbounded_) {
    if (test_object(i, ray, t_min, t_max, hit)) {
      found = true;
      if constexpr (kAnyHit) return true;
    }
  }
  if (nodes_.empty()) return found;
  const SlabTest slabs(ray);
  std::array<int, kMaxDepth> stack;
  int top = 0;
  stack[static_cast<std::size_t>(top++)] = 0;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[static_cast<std::size_t>(--top)])];
    if (!slabs.hits(node.bounds, t_min, t_max)) continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        if (test_object(order_[static_cast<std::size_t>(k)], ray, t_min, t_max, hit)) {
          found = true;
          if constexpr (kAnyHit) return true;
        }
      }
      continue;
    }
    // Push the farther child first so the nearer one is searched first and shrinks t_max.
    const bool left_first = ray.direction[node.axis] >= 0.0f;
    stack[static_cast<std::size_t>(top++)] = left_first ? node.right : node.first;
    stack[static_cast<std::size_t>(top++)] = left_first ? node.first : node.right;
  }
  return found;
}

std::optional<Hit> Scene::trace(const Ray& ray, float t_min, float t_max) const {
  Hit hit;
  if (!traverse<false>(ray, t_min, t_max, &hit)) return std::nullopt;
  hit.point = ray.at(hit.t);
  return hit;
}

bool Scene::occluded(const Ray& ray, float t_min, float t_max) const {
  return traverse<true>(ray, t_min, t_max, nullptr);
}

std::size_t Scene::objects_overlapping(const Aabb& region, std::span<int> out) const {
  std::size_t count = 0;
  auto add = [&](int object) {
    if (count < out.size()) out[count] = object;
    ++count;
  };
  for (const int i : unbounded_) add(i);
  if (nodes_.empty()) return count;
  std::array<int, kMaxDepth> stack;
  int top = 0;
  stack[static_cast<std::size_t>(top++)] = 0;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[static_cast<std::size_t>(--top)])];
    if (!overlaps(node.bounds, region)) continue;
    if (node.count == 0) {
      stack[static_cast<std::size_t>(top++)] = node.right;
      stack[static_cast<std::size_t>(top++)] = node.first;
      continue;
    }
    for (int k = node.first; k < node.first + node.count; ++k) {
      const int object = order_[static_cast<std::size_t>(k)];
      if (overlaps(object_slabs_[static_cast<std::size_t>(object)], region)) add(object);
    }
  }
  return count;
}

bool Scene::occluded_by(std::span<const int> objects, const Ray& ray, float t_min, float t_max) const {
  const SlabTest slabs(ray);
  for (const int i : objects)
    if (slabs.hits(object_slabs_[static_cast<std::size_t>(i)], t_min, t_max) && test_object(i, ray, t_min, t_max, nullptr))
      return true;
  return false;
}

Eigen::Vector3f Scene::albedo(const Hit& hit) const {
  require(hit.material >= 0 && hit.material < static_cast<int>(materials_.size()), "Scene::albedo: hit has no material");
  return evaluate(materials_[static_cast<std::size_t>(hit.material)].albedo, hit.uv);
}

}  // namespace intrinsic::synth
