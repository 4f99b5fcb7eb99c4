// COLMAP's binary model, little-endian:
//   cameras.bin   uint64 count; per camera: uint32 id, int32 model id, uint64 width, uint64 height,
//                 double params[parameter count of the model]
//   images.bin    uint64 count; per image: uint32 id, double qw qx qy qz, double tx ty tz,
//                 uint32 camera id, name (NUL-terminated), uint64 point count,
//                 per point: double x, double y, uint64 point3D id (2^64 - 1: none)
//   points3D.bin  uint64 count; per point: uint64 id, double x y z, uint8 r g b, double error,
//                 uint64 track length, per element: uint32 image id, uint32 point2D index

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "colmap_records.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::io::detail {
namespace {

static_assert(std::endian::native == std::endian::little, "the COLMAP binary reader assumes a little-endian host");

// A whole file in memory, read front to back; running out of bytes names the record.
class RecordReader {
 public:
  RecordReader(const ColmapSources& sources, ColmapRecordKind kind) : sources_(sources), kind_(kind) {
    const std::filesystem::path& path = sources.path(kind);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path.string() + ": cannot open file");
    bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) throw IoError(path.string() + ": read error");
  }

  // The record count at the start of the file.
  std::uint64_t count() {
    if (bytes_.size() < sizeof(std::uint64_t))
      throw ParseError(sources_.path(kind_).string(), "truncated: no record count");
    return take<std::uint64_t>();
  }
  void begin_record(std::size_t record) { record_ = record; }

  template <typename T>
  T take() {
    if (bytes_.size() - offset_ < sizeof(T)) fail("truncated");
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  double take_real(const char* name) {
    const double value = take<double>();
    if (!std::isfinite(value)) fail(std::string(name) + " is not finite");
    return value;
  }
  std::string take_string() {
    const auto end = std::find(bytes_.begin() + static_cast<std::ptrdiff_t>(offset_), bytes_.end(), '\0');
    if (end == bytes_.end()) fail("truncated: unterminated image name");
    std::string text(bytes_.begin() + static_cast<std::ptrdiff_t>(offset_), end);
    offset_ += text.size() + 1;
    return text;
  }
  // Fails unless `count` items of `item_size` bytes remain (guards allocations on corrupt counts).
  void expect_items(std::uint64_t count, std::size_t item_size, const char* what) {
    if (count > (bytes_.size() - offset_) / item_size)
      fail("truncated: " + std::to_string(count) + " " + what + " do not fit in the remaining " +
           std::to_string(bytes_.size() - offset_) + " bytes");
  }
  void expect_end() const {
    if (offset_ != bytes_.size())
      throw ParseError(sources_.path(kind_).string(),
                       std::to_string(bytes_.size() - offset_) + " bytes after the last record");
  }
  [[noreturn]] void fail(const std::string& what) const { sources_.fail_record(kind_, record_, what); }

 private:
  const ColmapSources& sources_;
  ColmapRecordKind kind_;
  std::vector<char> bytes_;
  std::size_t offset_ = 0;
  std::size_t record_ = 0;
};

void read_cameras(ColmapSources& sources, ColmapModel& model) {
  RecordReader in(sources, ColmapRecordKind::kCamera);
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record(record);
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
    for (int i = 0; i < colmap_parameter_count(camera.model); ++i) camera.params.push_back(in.take_real("a parameter"));
    if (!model.cameras.emplace(camera.id, camera).second) in.fail("duplicate camera id " + std::to_string(camera.id));
    sources.add(ColmapRecordKind::kCamera, camera.id, record);
  }
  in.expect_end();
}

void read_images(ColmapSources& sources, ColmapModel& model) {
  RecordReader in(sources, ColmapRecordKind::kImage);
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record(record);
    ColmapImage image;
    image.id = in.take<std::uint32_t>();
    const double qw = in.take_real("qw"), qx = in.take_real("qx"), qy = in.take_real("qy"), qz = in.take_real("qz");
    const auto rotation = rotation_from_colmap_quaternion(qw, qx, qy, qz);
    if (!rotation) in.fail("image " + std::to_string(image.id) + ": the quaternion is zero");
    image.camera_from_world.linear() = *rotation;
    const double tx = in.take_real("tx"), ty = in.take_real("ty"), tz = in.take_real("tz");
    image.camera_from_world.translation() = Eigen::Vector3d(tx, ty, tz);
    image.camera_id = in.take<std::uint32_t>();
    image.name = in.take_string();
    const auto points = in.take<std::uint64_t>();
    in.expect_items(points, 2 * sizeof(double) + sizeof(std::uint64_t), "2D points");
    image.points2d.resize(points);
    for (ColmapPoint2D& point : image.points2d) {
      const double x = in.take_real("x"), y = in.take_real("y");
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
  RecordReader in(sources, ColmapRecordKind::kPoint);
  const std::uint64_t count = in.count();
  for (std::size_t record = 0; record < count; ++record) {
    in.begin_record(record);
    ColmapPoint3D point;
    point.id = in.take<std::uint64_t>();
    if (point.id > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      in.fail("point3D id out of range");
    const double x = in.take_real("x"), y = in.take_real("y"), z = in.take_real("z");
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
