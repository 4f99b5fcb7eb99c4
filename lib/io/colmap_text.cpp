// COLMAP's text model: cameras.txt, images.txt (two lines per image), points3D.txt.

#include <Eigen/Geometry>

#include "colmap_records.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "text_lines.hpp"

namespace intrinsic::io {
namespace detail {
namespace {

void read_cameras(ColmapSources& sources, ColmapModel& model) {
  TextLines lines(sources.path(ColmapRecordKind::kCamera));
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_at_least(4, "CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    ColmapCamera camera;
    camera.id = fields.integer<std::uint32_t>(0, "CAMERA_ID");
    const auto model_id = parse_colmap_camera_model(std::string(fields[1]));
    if (!model_id)
      fields.fail("unsupported camera model '" + std::string(fields[1]) +
                  "' (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV)");
    camera.model = *model_id;
    camera.width = fields.integer<int>(2, "WIDTH");
    camera.height = fields.integer<int>(3, "HEIGHT");
    const std::size_t count = static_cast<std::size_t>(colmap_parameter_count(camera.model));
    if (fields.size() != 4 + count)
      fields.fail(to_string(camera.model) + " has " + std::to_string(count) + " parameters, found " +
                  std::to_string(fields.size() - 4));
    for (std::size_t i = 0; i < count; ++i) camera.params.push_back(fields.real(4 + i, "PARAMS[" + std::to_string(i) + "]"));
    if (!model.cameras.emplace(camera.id, camera).second) fields.fail("duplicate CAMERA_ID " + std::to_string(camera.id));
    sources.add(ColmapRecordKind::kCamera, camera.id, static_cast<std::size_t>(lines.line_number()));
  }
}

void read_images(ColmapSources& sources, ColmapModel& model) {
  TextLines lines(sources.path(ColmapRecordKind::kImage));
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_at_least(10, "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    ColmapImage image;
    image.id = fields.integer<std::uint32_t>(0, "IMAGE_ID");
    const auto rotation = rotation_from_colmap_quaternion(fields.real(1, "QW"), fields.real(2, "QX"),
                                                          fields.real(3, "QY"), fields.real(4, "QZ"));
    if (!rotation) fields.fail("the quaternion QW QX QY QZ is zero");
    image.camera_from_world.linear() = *rotation;
    image.camera_from_world.translation() = Eigen::Vector3d(fields.real(5, "TX"), fields.real(6, "TY"), fields.real(7, "TZ"));
    image.camera_id = fields.integer<std::uint32_t>(8, "CAMERA_ID");
    image.name = std::string(fields.rest(9));
    const int header_line = lines.line_number();
    if (!model.images.emplace(image.id, ColmapImage{}).second) fields.fail("duplicate IMAGE_ID " + std::to_string(image.id));

    // The POINTS2D line follows directly; it is empty for an image without keypoints.
    std::string points_line;
    if (!lines.next_raw(points_line)) lines.fail("image " + std::to_string(image.id) + " has no POINTS2D line");
    const LineFields points(lines, points_line);
    if (points.size() % 3 != 0)
      points.fail("POINTS2D must be triples X Y POINT3D_ID, found " + std::to_string(points.size()) + " values");
    image.points2d.resize(points.size() / 3);
    for (std::size_t i = 0; i < image.points2d.size(); ++i) {
      ColmapPoint2D& point = image.points2d[i];
      point.xy = {points.real(3 * i, "X"), points.real(3 * i + 1, "Y")};
      point.point3d_id = points.integer<std::int64_t>(3 * i + 2, "POINT3D_ID");
      if (point.point3d_id < -1) points.fail("POINT3D_ID must be -1 or a point id, found " + std::to_string(point.point3d_id));
    }
    model.image_file_order.push_back(image.id);
    model.images[image.id] = std::move(image);
    sources.add(ColmapRecordKind::kImage, model.image_file_order.back(), static_cast<std::size_t>(header_line));
  }
}

void read_points(ColmapSources& sources, ColmapModel& model) {
  TextLines lines(sources.path(ColmapRecordKind::kPoint));
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_at_least(8, "POINT3D_ID X Y Z R G B ERROR TRACK[]");
    if ((fields.size() - 8) % 2 != 0)
      fields.fail("TRACK must be pairs IMAGE_ID POINT2D_IDX, found " + std::to_string(fields.size() - 8) + " values");
    ColmapPoint3D point;
    point.id = fields.integer<std::uint64_t>(0, "POINT3D_ID");
    if (point.id > static_cast<std::uint64_t>(INT64_MAX)) fields.fail("POINT3D_ID out of range");
    point.xyz = {fields.real(1, "X"), fields.real(2, "Y"), fields.real(3, "Z")};
    point.color = {fields.integer<std::uint8_t>(4, "R"), fields.integer<std::uint8_t>(5, "G"),
                   fields.integer<std::uint8_t>(6, "B")};
    point.error = fields.real(7, "ERROR");
    for (std::size_t i = 8; i < fields.size(); i += 2)
      point.track.push_back({fields.integer<std::uint32_t>(i, "IMAGE_ID"), fields.integer<std::uint32_t>(i + 1, "POINT2D_IDX")});
    if (!model.points.emplace(point.id, point).second) fields.fail("duplicate POINT3D_ID " + std::to_string(point.id));
    sources.add(ColmapRecordKind::kPoint, point.id, static_cast<std::size_t>(lines.line_number()));
  }
}

std::string join_reals(const std::vector<double>& values) {
  std::string text;
  for (const double value : values) {
    if (!text.empty()) text += ' ';
    text += format_real(value);
  }
  return text;
}

}  // namespace

ColmapModel read_colmap_text(ColmapSources& sources) {
  ColmapModel model;
  read_cameras(sources, model);
  read_images(sources, model);
  read_points(sources, model);
  return model;
}

}  // namespace detail

void write_colmap_text(const std::filesystem::path& folder, const ColmapModel& model) {
  using detail::format_real;
  if (const auto problem = detail::find_colmap_problem(model))
    throw InvalidArgument("write_colmap_text: inconsistent model: " + problem->what);

  std::string cameras =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: " + std::to_string(model.cameras.size()) + "\n";
  for (const auto& [id, camera] : model.cameras)
    cameras += std::to_string(id) + " " + to_string(camera.model) + " " + std::to_string(camera.width) + " " +
               std::to_string(camera.height) + " " + detail::join_reals(camera.params) + "\n";

  std::size_t observations = 0;
  for (const auto& [id, point] : model.points) observations += point.track.size();
  const auto mean = [](std::size_t total, std::size_t count) {
    return format_real(count == 0 ? 0.0 : static_cast<double>(total) / static_cast<double>(count));
  };
  std::string images =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: " + std::to_string(model.images.size()) +
      ", mean observations per image: " + mean(observations, model.images.size()) + "\n";
  for (const std::uint32_t id : model.ordered_image_ids()) {
    const ColmapImage& image = model.images.at(id);
    Eigen::Quaterniond q(image.camera_from_world.rotation());
    q.normalize();
    if (q.w() < 0.0) q.coeffs() *= -1.0;
    const Eigen::Vector3d& t = image.camera_from_world.translation();
    images += std::to_string(id) + " " + detail::join_reals({q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()}) + " " +
              std::to_string(image.camera_id) + " " + image.name + "\n";
    std::string points;
    for (const ColmapPoint2D& point : image.points2d) {
      if (!points.empty()) points += ' ';
      points += format_real(point.xy.x()) + " " + format_real(point.xy.y()) + " " + std::to_string(point.point3d_id);
    }
    images += points + "\n";
  }

  std::string points =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      "# Number of points: " + std::to_string(model.points.size()) +
      ", mean track length: " + mean(observations, model.points.size()) + "\n";
  for (const auto& [id, point] : model.points) {
    points += std::to_string(id) + " " + detail::join_reals({point.xyz.x(), point.xyz.y(), point.xyz.z()}) + " " +
              std::to_string(point.color.x()) + " " + std::to_string(point.color.y()) + " " +
              std::to_string(point.color.z()) + " " + format_real(point.error);
    for (const ColmapTrackElement& element : point.track)
      points += " " + std::to_string(element.image_id) + " " + std::to_string(element.point2d_index);
    points += "\n";
  }

  write_text_atomically(folder / "cameras.txt", cameras);
  write_text_atomically(folder / "images.txt", images);
  write_text_atomically(folder / "points3D.txt", points);
}

}  // namespace intrinsic::io
