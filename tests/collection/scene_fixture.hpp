#pragma once

// A tiny exact photo collection for the collection tests: a ground plane with coloured square
// patches and a box on it, seen from above by pinhole cameras on a circle, each photo under its
// own sun (direction, colour, strength) plus a uniform ambient term, with hard box shadows.
// Radiance = albedo ⊙ (ambient + sun · max(0, n·l) · visible), evaluated exactly at pixel centres.
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "intrinsic/collection/photo_collection.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::collection::test {

struct Sun {
  Eigen::Vector3d direction;  // unit, toward the sun
  Eigen::Vector3d colour;     // strength included
  Eigen::Vector3d ambient;
};

struct Hit {
  double t = 0.0;
  Eigen::Vector3d normal;
  Eigen::Vector3d point;
};

class Scene {
 public:
  Eigen::Vector3d box_min{-0.5, -0.5, 0.0};
  Eigen::Vector3d box_max{0.5, 0.5, 1.0};
  double patch = 1.0;

  Eigen::Vector3d albedo(const Eigen::Vector3d& p) const {
    if (on_box(p)) return {0.5, 0.4, 0.3};
    static const Eigen::Vector3d colours[4] = {{0.8, 0.3, 0.2}, {0.2, 0.6, 0.3}, {0.3, 0.3, 0.8}, {0.7, 0.7, 0.6}};
    const long i = static_cast<long>(std::floor(p.x() / patch)), j = static_cast<long>(std::floor(p.y() / patch));
    return colours[((i + 2 * j) % 4 + 4) % 4];
  }

  // The nearest hit of the ground z = 0 or the box along origin + t·direction, t > 1e-9.
  std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
    std::optional<Hit> best;
    if (direction.z() < 0.0) {
      const double t = -origin.z() / direction.z();
      if (t > 1e-9) best = Hit{t, Eigen::Vector3d::UnitZ(), origin + t * direction};
    }
    double t_near = -1e300, t_far = 1e300;
    int axis = -1;
    double sign = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(direction[a]) < 1e-15) {
        if (origin[a] < box_min[a] || origin[a] > box_max[a]) return best;
        continue;
      }
      double t0 = (box_min[a] - origin[a]) / direction[a], t1 = (box_max[a] - origin[a]) / direction[a];
      double s = -1.0;
      if (t0 > t1) {
        std::swap(t0, t1);
        s = 1.0;
      }
      if (t0 > t_near) {
        t_near = t0;
        axis = a;
        sign = s;
      }
      t_far = std::min(t_far, t1);
    }
    if (axis >= 0 && t_near <= t_far && t_near > 1e-9 && (!best || t_near < best->t)) {
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[axis] = sign;
      best = Hit{t_near, normal, origin + t_near * direction};
    }
    return best;
  }

  bool on_box(const Eigen::Vector3d& p) const {
    return (p.array() >= box_min.array() - 1e-9).all() && (p.array() <= box_max.array() + 1e-9).all();
  }

  // Whether the segment from p (on a surface with normal n) to `target` is free.
  bool visible(const Eigen::Vector3d& p, const Eigen::Vector3d& normal, const Eigen::Vector3d& target) const {
    const Eigen::Vector3d start = p + 1e-6 * normal;
    const Eigen::Vector3d d = target - start;
    const auto hit = intersect(start, d.normalized());
    return !hit || hit->t >= d.norm() - 1e-6;
  }

  Eigen::Vector3d illumination(const Eigen::Vector3d& p, const Eigen::Vector3d& normal, const Sun& sun) const {
    const double cosine = std::max(0.0, normal.dot(sun.direction));
    const bool lit = cosine > 0.0 && visible(p, normal, p + 100.0 * sun.direction);
    return sun.ambient + (lit ? cosine : 0.0) * sun.colour;
  }

  Eigen::Vector3d normal_at(const Eigen::Vector3d& p) const {
    if (!on_box(p)) return Eigen::Vector3d::UnitZ();
    for (int a = 0; a < 3; ++a) {
      if (std::abs(p[a] - box_max[a]) < 1e-7) return Eigen::Vector3d::Unit(a);
      if (a < 2 && std::abs(p[a] - box_min[a]) < 1e-7) return -Eigen::Vector3d::Unit(a);
    }
    return Eigen::Vector3d::UnitZ();
  }
};

// A camera at `eye` looking at `target`, z up in the world.
inline Rigid3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Rigid3d world_from_camera = Rigid3d::Identity();
  world_from_camera.linear() << right, down, forward;
  world_from_camera.translation() = eye;
  return world_from_camera;
}

struct RenderedCollection {
  Scene scene;
  std::vector<CollectionPhoto> photos;
  std::vector<ImageF> true_albedo, true_illumination;
  std::vector<Sun> suns;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::vector<int>> visibility;

  PhotoCollection collection(std::vector<int> decomposed) const {
    return make_photo_collection(photos, points, visibility, std::move(decomposed));
  }
};

struct CollectionSpec {
  int photos = 8;
  int width = 96;
  int height = 72;
  float focal = 80.0f;
  // Sun azimuths spread over [azimuth_start, azimuth_start + azimuth_range] (radians).
  double azimuth_start = 0.0;
  double azimuth_range = 2.0 * std::numbers::pi;
  double elevation = 0.7;
  double point_spacing = 0.25;  // points on the ground grid, kept 0.1 m away from patch edges
};

inline RenderedCollection render_collection(const CollectionSpec& spec) {
  RenderedCollection out;
  const Scene& scene = out.scene;
  PinholeCamera camera;
  camera.width = spec.width;
  camera.height = spec.height;
  camera.fx = camera.fy = spec.focal;
  camera.cx = (spec.width - 1) / 2.0f;
  camera.cy = (spec.height - 1) / 2.0f;
  for (int k = 0; k < spec.photos; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / spec.photos + 0.3;
    const Eigen::Vector3d eye(6.0 * std::cos(angle), 6.0 * std::sin(angle), 5.0 + 0.3 * (k % 3));
    CollectionPhoto photo;
    photo.image_id = static_cast<std::uint32_t>(k + 1);
    photo.name = "photo_" + std::to_string(k) + ".exr";
    photo.camera = camera;
    photo.world_from_camera = look_at(eye, Eigen::Vector3d(0.2 * std::sin(k), 0.2 * std::cos(k), 0.0));
    const double azimuth = spec.azimuth_start + spec.azimuth_range * (k + 0.5) / spec.photos;
    const double elevation = spec.elevation + 0.1 * std::sin(1.7 * k);
    Sun sun;
    sun.direction = Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                                    std::sin(elevation));
    sun.colour = (1.0 + 0.8 * std::sin(2.3 * k)) * Eigen::Vector3d(1.0, 0.9 + 0.1 * std::cos(k), 0.8 + 0.15 * std::sin(3.1 * k));
    sun.ambient = (0.25 + 0.1 * std::cos(1.3 * k)) * Eigen::Vector3d(0.8, 0.9, 1.1);
    ImageF radiance(spec.width, spec.height, 3), albedo(spec.width, spec.height, 3), shading(spec.width, spec.height, 3);
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x) {
        const Eigen::Vector3d ray = photo.world_from_camera.linear() * camera.ray(x, y).cast<double>().normalized();
        const auto hit = scene.intersect(eye, ray);
        if (!hit) continue;
        const Eigen::Vector3d a = scene.albedo(hit->point);
        const Eigen::Vector3d s = scene.illumination(hit->point, hit->normal, sun);
        for (int c = 0; c < 3; ++c) {
          albedo(x, y, c) = static_cast<float>(a[c]);
          shading(x, y, c) = static_cast<float>(s[c]);
          radiance(x, y, c) = static_cast<float>(a[c] * s[c]);
        }
      }
    photo.radiance = radiance;
    out.photos.push_back(photo);
    out.true_albedo.push_back(albedo);
    out.true_illumination.push_back(shading);
    out.suns.push_back(sun);
  }
  // Points: on the ground grid away from patch edges, and on the box top.
  std::vector<Eigen::Vector3d> candidates;
  for (double x = -3.0; x < 3.0; x += spec.point_spacing)
    for (double y = -3.0; y < 3.0; y += spec.point_spacing) {
      const double px = x + 0.5 * spec.point_spacing, py = y + 0.5 * spec.point_spacing;
      const double fx = px - std::floor(px), fy = py - std::floor(py);
      if (fx < 0.1 || fx > 0.9 || fy < 0.1 || fy > 0.9) continue;
      const Eigen::Vector3d p(px, py, 0.0);
      if (scene.on_box(p)) continue;
      candidates.push_back(p);
    }
  for (double x = -0.375; x < 0.5; x += 0.25)
    for (double y = -0.375; y < 0.5; y += 0.25) candidates.emplace_back(x, y, 1.0);
  for (const Eigen::Vector3d& p : candidates) {
    std::vector<int> seen;
    for (int k = 0; k < spec.photos; ++k) {
      const CollectionPhoto& photo = out.photos[k];
      if (photo.pixel_of(p.cast<float>()) < 0) continue;
      if (scene.visible(p, scene.normal_at(p), photo.world_from_camera.translation())) seen.push_back(k);
    }
    if (seen.size() >= 2) {
      out.points.push_back(p.cast<float>());
      out.visibility.push_back(seen);
    }
  }
  return out;
}

// The collection as an exact COLMAP model: one PINHOLE camera, images 1..N named as the photos,
// points with tracks of 2D observations at the exact projections (COLMAP pixel convention).
inline io::ColmapModel colmap_model(const RenderedCollection& rendered) {
  io::ColmapModel model;
  const PinholeCamera& camera = rendered.photos.front().camera;
  model.cameras[1] = io::ColmapCamera::from_pinhole(1, camera);
  for (const CollectionPhoto& photo : rendered.photos) {
    io::ColmapImage image;
    image.id = photo.image_id;
    image.name = photo.name;
    image.camera_id = 1;
    image.camera_from_world = photo.world_from_camera.inverse();
    model.images[image.id] = image;
  }
  for (std::size_t i = 0; i < rendered.points.size(); ++i) {
    io::ColmapPoint3D point;
    point.id = i + 1;
    point.xyz = rendered.points[i].cast<double>();
    for (const int k : rendered.visibility[i]) {
      io::ColmapImage& image = model.images[rendered.photos[k].image_id];
      const Eigen::Vector3d in_camera = image.camera_from_world * point.xyz;
      io::ColmapPoint2D observation;
      observation.xy = camera.project(in_camera.cast<float>()).cast<double>().array() + io::kColmapPixelOffset;
      observation.point3d_id = static_cast<std::int64_t>(point.id);
      point.track.push_back({image.id, static_cast<std::uint32_t>(image.points2d.size())});
      image.points2d.push_back(observation);
    }
    model.points[point.id] = point;
  }
  return model;
}

}  // namespace intrinsic::collection::test
