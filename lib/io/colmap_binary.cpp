// COLMAP's binary model, little-endian:
//   cameras.bin   uint64 count; per camera: uint32 id, int32 model id, uint64 width, uint64 height,
//                 double params[parameter count of the model]
//   images.bin    uint64 count; per image: uint32 id, double qw qx qy qz, double tx ty tz,
//                 uint32 camera id, name (NUL-terminated), uint64 point count,
//                 per point: double x, double y, uint64 point3D id (2^64 - 1: none)
//   points3D.bin  uint64 count; per point: uint64 id, double x y z, uint8 r g b, double error,
//                 uint64 track length, per element: uint32 image id, uint32 point2D index

#include <limits>

#include "byte_reader.hpp"
#include "colmap_records.hpp"

namespace intrinsic::io::detail {
namespace {

void read_cameras(ColmapSources& sources, ColmapModel& model) {
  ByteReader in(sources.path(ColmapRecordKind::kCamera));
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record("record " + std::to_string(record));
    ColmapCamera camera;
    camera.id = in.take<std::uint32_t>();
    const auto model_id = in.take<std::int32_t>();
    if (model_id < 0 || model_id > static_cast<std::int32_t>(ColmapCameraModel::kOpenCV))
      in.fail("camera " + std::to_string(camera.id) + ": unsupported camera model id " + std::to_string(model_id) +
              " (supported: 0-4, SIMPLE_PINHOLE to OPENCV)");
    camera.model = static_cast<ColmapCameraModel>(model_id);
    const auto width = in.take<std::uint64_t>();
    const auto height = in.take<std::uint64_t>();
    constexpr auto kMaxSize = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
    if (width > kMaxSize || height > kMaxSize) in.fail("camera " + std::to_string(camera.id) + ": size out of range");
    camera.width = static_cast<int>(width);
    camera.height = static_cast<int>(height);
    for (int i = 0; i < colmap_parameter_count(camera.model); ++i) camera.params.push_back(in.take_finite("a parameter"));
    if (!model.cameras.emplace(camera.id, camera).second) in.fail("duplicate camera id " + std::to_string(camera.id));
    sources.add(ColmapRecordKind::kCamera, camera.id, record);
  }
  in.expect_end();
}

void read_images(ColmapSources& sources, ColmapModel& model) {
  ByteReader in(sources.path(ColmapRecordKind::kImage));
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record("record " + std::to_string(record));
    ColmapImage image;
    image.id = in.take<std::uint32_t>();
    const double qw = in.take_finite("qw"), qx = in.take_finite("qx"), qy = in.take_finite("qy"), qz = in.take_finite("qz");
    const auto rotation = rotation_from_colmap_quaternion(qw, qx, qy, qz);
    if (!rotation) in.fail("image " + std::to_string(image.id) + ": the quaternion is zero");
    image.camera_from_world.linear() = *rotation;
    const double tx = in.take_finite("tx"), ty = in.take_finite("ty"), tz = in.take_finite("tz");
    image.camera_from_world.translation() = Eigen::Vector3d(tx, ty, tz);
    image.camera_id = in.take<std::uint32_t>();
    image.name = in.take_string();
    const auto points = in.take<std::uint64_t>();
    in.expect_items(points, 2 * sizeof(double) + sizeof(std::uint64_t), "2D points");
    image.points2d.resize(points);
    for (ColmapPoint2D& point : image.points2d) {
      const double x = in.take_finite("x"), y = in.take_finite("y");
      point.xy = {x, y};
      const auto id = in.take<std::uint64_t>();
      if (id == std::numeric_limits<std::uint64_t>::max()) continue;  // not triangulated (-1)
      if (id > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        in.fail("image " + std::to_string(image.id) + ": point3D id out of range");
      point.point3d_id = static_cast<std::int64_t>(id);
    }
    const std::uint32_t id = image.id;
    if (!model.images.emplace(id, std::move(image)).second) in.fail("duplicate image id " + std::to_string(id));
    model.image_file_order.push_back(id);
    sources.add(ColmapRecordKind::kImage, id, record);
  }
  in.expect_end();
}

void read_points(ColmapSources& sources, ColmapModel& model) {
  ByteReader in(sources.path(ColmapRecordKind::kPoint));
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record("record " + std::to_string(record));
    ColmapPoint3D point;
    point.id = in.take<std::uint64_t>();
    if (point.id > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      in.fail("point3D id out of range");
    const double x = in.take_finite("x"), y = in.take_finite("y"), z = in.take_finite("z");
    point.xyz = {x, y, z};
    const auto r = in.take<std::uint8_t>(), g = in.take<std::uint8_t>(), b = in.take<std::uint8_t>();
    point.color = {r, g, b};
    point.error = in.take<double>();
    const auto length = in.take<std::uint64_t>();
    in.expect_items(length, 2 * sizeof(std::uint32_t), "track elements");
    point.track.resize(length);
    for (ColmapTrackElement& element : point.track) {
      element.image_id = in.take<std::uint32_t>();
      element.point2d_index = in.take<std::uint32_t>();
    }
    const std::uint64_t id = point.id;
    if (!model.points.emplace(id, std::move(point)).second) in.fail("duplicate point3D id " + std::to_string(id));
    sources.add(ColmapRecordKind::kPoint, id, record);
  }
  in.expect_end();
}

}  // namespace

ColmapModel read_colmap_binary(ColmapSources& sources) {
  ColmapModel model;
  read_cameras(sources, model);
  read_images(sources, model);
  read_points(sources, model);
  return model;
}

}  // namespace intrinsic::io::detail
