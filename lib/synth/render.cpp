#include "intrinsic/synth/render.hpp"

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::synth {

Ray camera_ray(const PinholeCamera& camera, const Rigid3d& world_from_camera, const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d in_camera((pixel.x() - camera.cx) / camera.fx, (pixel.y() - camera.cy) / camera.fy, 1.0);
  return Ray{world_from_camera.translation().cast<float>(),
             (world_from_camera.linear() * in_camera).normalized().cast<float>()};
}

SurfaceSample sample_pixel(const Shader& shader, const PinholeCamera& camera, const Rigid3d& world_from_camera,
                           const Eigen::Vector2d& pixel) {
  const Ray ray = camera_ray(camera, world_from_camera, pixel);
  SurfaceSample out;
  const auto hit = shader.scene().trace(ray);
  if (!hit) {
    out.radiance = shader.lighting().background(ray.direction);
    return out;
  }
  const Eigen::Vector3d in_camera((pixel.x() - camera.cx) / camera.fx, (pixel.y() - camera.cy) / camera.fy, 1.0);
  out.hit = true;
  out.distance = hit->t;
  // The unit ray's z component in the camera frame is 1 / |in_camera|.
  out.depth = static_cast<float>(static_cast<double>(hit->t) / in_camera.norm());
  out.point = hit->point;
  out.normal = hit->normal;
  out.albedo = shader.scene().albedo(*hit);
  out.shading = shader.shading(hit->point, hit->normal);
  out.radiance = out.albedo.cwiseProduct(out.shading);
  out.object = hit->object;
  out.material = hit->material;
  return out;
}

RenderedFrame render(const Scene& scene, const Lighting& lighting, const PinholeCamera& camera,
                     const Rigid3d& world_from_camera) {
  camera.validate();
  require(scene.objects().size() < 65535 && scene.materials().size() < 65535,
          "render: object and material ids must fit 16 bits");
  const Shader shader(scene, lighting);
  const int w = camera.width, h = camera.height;
  RenderedFrame f{ImageF(w, h, 3), ImageF(w, h, 3), ImageF(w, h, 3), ImageF(w, h, 1),
                  ImageF(w, h, 3), ImageU16(w, h, 1), ImageU16(w, h, 1)};
  const Eigen::Matrix3f camera_from_world = world_from_camera.linear().transpose().cast<float>();
  // Each pixel is written by exactly one chunk and depends on nothing else: thread-count
  // independent by construction.
  parallel_for(h, [&](std::int64_t first, std::int64_t last) {
    for (int y = static_cast<int>(first); y < static_cast<int>(last); ++y) {
      for (int x = 0; x < w; ++x) {
        const SurfaceSample s = sample_pixel(shader, camera, world_from_camera, Eigen::Vector2d(x, y));
        Eigen::Map<Eigen::Vector3f>(f.image.pixel(x, y)) = s.radiance;
        if (!s.hit) continue;
        Eigen::Map<Eigen::Vector3f>(f.albedo.pixel(x, y)) = s.albedo;
        Eigen::Map<Eigen::Vector3f>(f.shading.pixel(x, y)) = s.shading;
        Eigen::Map<Eigen::Vector3f>(f.normals.pixel(x, y)) = camera_from_world * s.normal;
        f.depth(x, y) = s.depth;
        f.object_id(x, y) = static_cast<std::uint16_t>(s.object + 1);
        f.material_id(x, y) = static_cast<std::uint16_t>(s.material + 1);
      }
    }
  });
  return f;
}

}  // namespace intrinsic::synth
