#include "intrinsic/io/colmap.hpp"

#include <unordered_set>

#include <Eigen/Geometry>

#include "colmap_records.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::io {
namespace detail {
namespace {

std::string describe_image(const ColmapImage& image) {
  return "image " + std::to_string(image.id) + " (" + image.name + ")";
}

std::optional<ColmapProblem> find_camera_problem(const ColmapCamera& camera) {
  const std::string what = "camera " + std::to_string(camera.id) + ": ";
  const int expected = colmap_parameter_count(camera.model);
  if (static_cast<int>(camera.params.size()) != expected)
    return ColmapProblem{ColmapRecordKind::kCamera, camera.id,
                         what + to_string(camera.model) + " has " + std::to_string(expected) + " parameters, found " +
                             std::to_string(camera.params.size())};
  if (camera.width <= 0 || camera.height <= 0)
    return ColmapProblem{ColmapRecordKind::kCamera, camera.id,
                         what + "invalid size " + std::to_string(camera.width) + "x" + std::to_string(camera.height)};
  return std::nullopt;
}

// (image id, 2D point index) as one key.
std::uint64_t observation_key(std::uint32_t image_id, std::uint32_t point2d_index) {
  return (static_cast<std::uint64_t>(image_id) << 32) | point2d_index;
}

}  // namespace

std::optional<ColmapProblem> find_colmap_problem(const ColmapModel& model) {
  for (const auto& [id, camera] : model.cameras) {
    if (id != camera.id) return ColmapProblem{ColmapRecordKind::kCamera, id, "camera " + std::to_string(id) + ": stored under another id"};
    if (auto problem = find_camera_problem(camera)) return problem;
  }
  for (const auto& [id, image] : model.images) {
    const auto problem = [&, id = id, &image = image](const std::string& what) {
      return ColmapProblem{ColmapRecordKind::kImage, id, describe_image(image) + ": " + what};
    };
    if (id != image.id) return problem("stored under another id");
    if (!model.cameras.contains(image.camera_id)) return problem("names unknown camera " + std::to_string(image.camera_id));
    for (std::size_t i = 0; i < image.points2d.size(); ++i) {
      const std::int64_t point_id = image.points2d[i].point3d_id;
      if (point_id == -1) continue;
      if (point_id < 0 || !model.points.contains(static_cast<std::uint64_t>(point_id)))
        return problem("2D point " + std::to_string(i) + " names unknown 3D point " + std::to_string(point_id));
    }
  }
  if (!model.image_file_order.empty()) {
    std::unordered_set<std::uint32_t> listed;
    for (const std::uint32_t id : model.image_file_order)
      if (!model.images.contains(id) || !listed.insert(id).second)
        return ColmapProblem{ColmapRecordKind::kImage, id,
                             "image_file_order lists image " + std::to_string(id) +
                                 (model.images.contains(id) ? " twice" : ", which does not exist")};
    for (const auto& [id, image] : model.images)
      if (!listed.contains(id))
        return ColmapProblem{ColmapRecordKind::kImage, id, "image_file_order does not list " + describe_image(image)};
  }
  // Every track element must name a 2D point that names the track's point, and every
  // triangulated 2D point must be in its point's track: observations and tracks are one set.
  std::unordered_set<std::uint64_t> observations;
  for (const auto& [id, point] : model.points) {
    const auto problem = [id = id](const std::string& what) {
      return ColmapProblem{ColmapRecordKind::kPoint, id, "3D point " + std::to_string(id) + ": " + what};
    };
    if (id != point.id) return problem("stored under another id");
    for (std::size_t e = 0; e < point.track.size(); ++e) {
      const ColmapTrackElement& element = point.track[e];
      const auto which = [&] {  // only on failure: models have millions of track elements
        return "track element " + std::to_string(e) + " (image " + std::to_string(element.image_id) + ", 2D point " +
               std::to_string(element.point2d_index) + ")";
      };
      const auto image = model.images.find(element.image_id);
      if (image == model.images.end()) return problem(which() + " names an unknown image");
      if (element.point2d_index >= image->second.points2d.size())
        return problem(which() + " is out of range: the image has " + std::to_string(image->second.points2d.size()) +
                       " 2D points");
      const std::int64_t named = image->second.points2d[element.point2d_index].point3d_id;
      if (named != static_cast<std::int64_t>(id))
        return problem(which() + " names a 2D point of 3D point " + std::to_string(named));
      if (!observations.insert(observation_key(element.image_id, element.point2d_index)).second)
        return problem(which() + " is listed twice");
    }
  }
  for (const auto& [id, image] : model.images)
    for (std::size_t i = 0; i < image.points2d.size(); ++i)
      if (image.points2d[i].point3d_id != -1 &&
          !observations.contains(observation_key(id, static_cast<std::uint32_t>(i))))
        return ColmapProblem{ColmapRecordKind::kImage, id,
                             describe_image(image) + ": 2D point " + std::to_string(i) + " names 3D point " +
                                 std::to_string(image.points2d[i].point3d_id) + ", whose track does not list it"};
  return std::nullopt;
}

ColmapSources::ColmapSources(const std::filesystem::path& folder, const std::string& extension)
    : binary_(extension == ".bin"),
      paths_{folder / ("cameras" + extension), folder / ("images" + extension), folder / ("points3D" + extension)} {}

void ColmapSources::fail(const ColmapProblem& problem) const {
  const std::string file = path(problem.kind).string();
  const auto& positions = positions_[index(problem.kind)];
  const auto position = positions.find(problem.id);
  if (position == positions.end()) throw ParseError(file, problem.what);
  if (binary_) throw ParseError(file, "record " + std::to_string(position->second) + ": " + problem.what);
  throw ParseError(file, static_cast<int>(position->second), problem.what);
}

std::optional<Eigen::Matrix3d> rotation_from_colmap_quaternion(double qw, double qx, double qy, double qz) {
  const Eigen::Quaterniond q(qw, qx, qy, qz);
  if (!(q.norm() > 1e-12)) return std::nullopt;
  return q.normalized().toRotationMatrix();
}

}  // namespace detail

const ColmapImage* ColmapModel::find_image(const std::string& name) const {
  for (const auto& [id, image] : images)
    if (image.name == name) return &image;
  return nullptr;
}

std::vector<std::uint32_t> ColmapModel::ordered_image_ids() const {
  if (!image_file_order.empty()) return image_file_order;
  std::vector<std::uint32_t> ids;
  ids.reserve(images.size());
  for (const auto& [id, image] : images) ids.push_back(id);
  return ids;
}

void ColmapModel::check_consistency(const std::string& source) const {
  if (const auto problem = detail::find_colmap_problem(*this)) throw ParseError(source, problem->what);
}

ColmapModel read_colmap_model(const std::filesystem::path& folder) {
  const auto complete = [&](const std::string& extension) {
    const detail::ColmapSources sources(folder, extension);
    for (const auto kind : {detail::ColmapRecordKind::kCamera, detail::ColmapRecordKind::kImage,
                            detail::ColmapRecordKind::kPoint})
      if (!std::filesystem::is_regular_file(sources.path(kind))) return false;
    return true;
  };
  const bool binary = complete(".bin");
  if (!binary && !complete(".txt"))
    throw IoError(folder.string() + ": no COLMAP model (cameras, images and points3D, all .bin or all .txt)");
  detail::ColmapSources sources(folder, binary ? ".bin" : ".txt");
  ColmapModel model = binary ? detail::read_colmap_binary(sources) : detail::read_colmap_text(sources);
  if (const auto problem = detail::find_colmap_problem(model)) sources.fail(*problem);
  return model;
}

}  // namespace intrinsic::io
