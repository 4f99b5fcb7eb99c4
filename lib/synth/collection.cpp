#include "intrinsic/synth/collection.hpp"

#include <cmath>
#include <string>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/synth/random.hpp"
#include "intrinsic/synth/render.hpp"
#include "intrinsic/synth/shader.hpp"

namespace intrinsic::synth {
namespace {

void check(bool ok, const char* field, const std::string& why) {
  if (!ok) throw InvalidArgument(std::string("TrackOptions.") + field + " is invalid: " + why);
}

// A sampled surface point and the views that observe it.
struct Sample {
  Eigen::Vector3d point;
  int object = -1;
  std::vector<std::pair<int, Eigen::Vector2d>> observations;  // view index, library pixel
  Eigen::Vector3f radiance_sum = Eigen::Vector3f::Zero();
};

// The pixel where a camera sees `point` and the hit of its ray there, when it sees it.
std::optional<std::pair<Eigen::Vector2d, Hit>> observation(const Scene& scene, const PinholeCamera& camera,
                                                           const Rigid3d& world_from_camera, const Eigen::Vector3d& point,
                                                           int object, const TrackOptions& options) {
  const Eigen::Vector3d in_camera = world_from_camera.inverse() * point;
  if (in_camera.z() <= 1e-6) return std::nullopt;
  const Eigen::Vector2d pixel(camera.fx * in_camera.x() / in_camera.z() + camera.cx,
                              camera.fy * in_camera.y() / in_camera.z() + camera.cy);
  if (!camera.contains(pixel.cast<float>())) return std::nullopt;
  const Eigen::Vector3d offset = point - world_from_camera.translation();
  const double distance = offset.norm();
  const Ray ray{world_from_camera.translation().cast<float>(), (offset / distance).cast<float>()};
  const auto hit = scene.trace(ray);
  if (!hit || hit->object != object) return std::nullopt;
  if (std::abs(static_cast<double>(hit->t) - distance) > options.visibility_tolerance) return std::nullopt;
  if (std::abs(hit->normal.dot(ray.direction)) < options.min_view_cosine) return std::nullopt;
  return std::pair{pixel, *hit};
}

}  // namespace

void TrackOptions::validate() const {
  check(points_per_view >= 1, "points_per_view", "must be >= 1");
  check(min_track_length >= 1, "min_track_length", "must be >= 1");
  check(min_view_cosine >= 0.0 && min_view_cosine < 1.0, "min_view_cosine", "must lie in [0, 1)");
  check(visibility_tolerance > 0.0, "visibility_tolerance", "must be > 0");
}

std::optional<Eigen::Vector2d> observe(const Scene& scene, const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                       const Eigen::Vector3d& point, int object, const TrackOptions& options) {
  const auto seen = observation(scene, camera, world_from_camera, point, object, options);
  if (!seen) return std::nullopt;
  return seen->first;
}

io::ColmapModel make_colmap_model(const Scene& scene, const PinholeCamera& camera,
                                  const std::vector<CollectionView>& views, const TrackOptions& options) {
  options.validate();
  camera.validate();
  const int n = static_cast<int>(views.size());
  std::vector<Shader> shaders;
  shaders.reserve(views.size());
  for (const CollectionView& view : views) shaders.emplace_back(scene, view.lighting);

  // A jittered grid of about points_per_view pixels with the image's aspect ratio.
  const int columns = std::max(1, static_cast<int>(std::lround(
                                      std::sqrt(options.points_per_view * static_cast<double>(camera.width) / camera.height))));
  const int rows = std::max(1, (options.points_per_view + columns - 1) / columns);
  const std::int64_t per_view = static_cast<std::int64_t>(columns) * rows;
  std::vector<Sample> samples(static_cast<std::size_t>(per_view * n));
  parallel_for(per_view * n, [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t k = first; k < last; ++k) {
      const int view = static_cast<int>(k / per_view);
      const int cell = static_cast<int>(k % per_view);
      const double jx = to_unit(hash64(options.seed, static_cast<std::uint64_t>(view), static_cast<std::uint64_t>(cell), 0));
      const double jy = to_unit(hash64(options.seed, static_cast<std::uint64_t>(view), static_cast<std::uint64_t>(cell), 1));
      const Eigen::Vector2d pixel((cell % columns + jx) * camera.width / columns - 0.5,
                                  (cell / columns + jy) * camera.height / rows - 0.5);
      const Rigid3d& pose = views[static_cast<std::size_t>(view)].world_from_camera;
      const auto hit = scene.trace(camera_ray(camera, pose, pixel));
      if (!hit) continue;
      Sample& sample = samples[static_cast<std::size_t>(k)];
      sample.point = hit->point.cast<double>();
      sample.object = hit->object;
      for (int other = 0; other < n; ++other) {
        const auto seen = observation(scene, camera, views[static_cast<std::size_t>(other)].world_from_camera,
                                      sample.point, sample.object, options);
        if (!seen) continue;
        sample.observations.emplace_back(other, seen->first);
        // The radiance that view records there, under its own light.
        const Hit& there = seen->second;
        sample.radiance_sum +=
            scene.albedo(there).cwiseProduct(shaders[static_cast<std::size_t>(other)].shading(there.point, there.normal));
      }
    }
  });

  io::ColmapModel model;
  model.cameras[1] = io::ColmapCamera::from_pinhole(1, camera);
  for (int view = 0; view < n; ++view) {
    io::ColmapImage image;
    image.id = static_cast<std::uint32_t>(view + 1);
    image.name = views[static_cast<std::size_t>(view)].name + ".png";
    image.camera_id = 1;
    image.camera_from_world = views[static_cast<std::size_t>(view)].world_from_camera.inverse();
    model.images[image.id] = image;
  }
  std::uint64_t next_id = 1;
  for (const Sample& sample : samples) {
    if (static_cast<int>(sample.observations.size()) < options.min_track_length) continue;
    io::ColmapPoint3D point;
    point.id = next_id++;
    point.xyz = sample.point;
    const Eigen::Vector3f mean = sample.radiance_sum / static_cast<float>(sample.observations.size());
    for (int c = 0; c < 3; ++c)
      point.color[c] = static_cast<std::uint8_t>(std::lround(255.0f * linear_to_srgb(mean[c])));
    for (const auto& [view, pixel] : sample.observations) {
      io::ColmapImage& image = model.images[static_cast<std::uint32_t>(view + 1)];
      point.track.push_back({image.id, static_cast<std::uint32_t>(image.points2d.size())});
      image.points2d.push_back({pixel + Eigen::Vector2d::Constant(io::kColmapPixelOffset), static_cast<std::int64_t>(point.id)});
    }
    model.points[point.id] = std::move(point);
  }
  return model;
}

}  // namespace intrinsic::synth
