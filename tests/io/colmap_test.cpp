#include "intrinsic/io/colmap.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>

#include <Eigen/Geometry>

#include "intrinsic/core/error.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

template <typename E, typename F>
void expect_error(F&& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "no exception; expected one naming '" << part << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "message: " << e.what();
  }
}

ColmapCamera make_camera(std::uint32_t id, ColmapCameraModel model, std::vector<double> params, int width = 120,
                         int height = 90) {
  ColmapCamera camera;
  camera.id = id;
  camera.model = model;
  camera.width = width;
  camera.height = height;
  camera.params = std::move(params);
  return camera;
}

// One camera of each model, with distortion of a real lens's strength over its image.
std::vector<ColmapCamera> cameras_of_every_model() {
  return {make_camera(1, ColmapCameraModel::kSimplePinhole, {100, 60, 45}),
          make_camera(2, ColmapCameraModel::kPinhole, {100, 120, 59.5, 45.25}),
          make_camera(3, ColmapCameraModel::kSimpleRadial, {100, 60, 45, -0.12}),
          make_camera(4, ColmapCameraModel::kRadial, {100, 60, 45, 0.1, -0.02}),
          make_camera(5, ColmapCameraModel::kOpenCV, {200, 210, 60, 45, -0.2, 0.05, 0.001, -0.002})};
}

// ---------------------------------------------------------------------------------------------
// Camera models

TEST(ColmapCamera, ModelNamesIdsAndParameterCounts) {
  const std::vector<std::pair<std::string, int>> expected = {
      {"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4}, {"SIMPLE_RADIAL", 4}, {"RADIAL", 5}, {"OPENCV", 8}};
  for (int id = 0; id < 5; ++id) {
    const auto model = static_cast<ColmapCameraModel>(id);
    EXPECT_EQ(to_string(model), expected[id].first);
    EXPECT_EQ(colmap_parameter_count(model), expected[id].second);
    EXPECT_EQ(parse_colmap_camera_model(expected[id].first), model);
  }
  EXPECT_FALSE(parse_colmap_camera_model("OPENCV_FISHEYE"));
  EXPECT_FALSE(parse_colmap_camera_model("pinhole"));
}

TEST(ColmapCamera, ProjectionMatchesHandComputedValues) {
  // Worked by hand from COLMAP's formulas (see colmap.hpp).
  const auto simple_pinhole = make_camera(1, ColmapCameraModel::kSimplePinhole, {100, 50, 40});
  EXPECT_LT((simple_pinhole.project({0.4, -0.2, 2}) - Eigen::Vector2d(70, 30)).norm(), 1e-12);
  const auto pinhole = make_camera(1, ColmapCameraModel::kPinhole, {100, 120, 50, 40});
  EXPECT_LT((pinhole.project({0.2, -0.1, 1}) - Eigen::Vector2d(70, 28)).norm(), 1e-12);
  // u = 0.2, v = -0.1, r^2 = 0.05: factor 1 + 0.1 * 0.05.
  const auto simple_radial = make_camera(1, ColmapCameraModel::kSimpleRadial, {100, 50, 40, 0.1});
  EXPECT_LT((simple_radial.project({0.2, -0.1, 1}) - Eigen::Vector2d(70.1, 29.95)).norm(), 1e-12);
  // u = 0.2, v = 0.1, r^2 = 0.05: factor 1 + 0.1 * 0.05 + 0.01 * 0.0025 = 1.005025.
  const auto radial = make_camera(1, ColmapCameraModel::kRadial, {100, 50, 40, 0.1, 0.01});
  EXPECT_LT((radial.project({0.4, 0.2, 2}) - Eigen::Vector2d(70.1005, 50.05025)).norm(), 1e-12);
  // u = 0.3, v = -0.2: radial -0.025155, du = -0.0075465 - 0.00012 - 0.00062 = -0.0082865,
  // dv = 0.005031 + 0.00024 + 0.00021 = 0.005481.
  const auto opencv = make_camera(1, ColmapCameraModel::kOpenCV, {200, 210, 60, 45, -0.2, 0.05, 0.001, -0.002});
  EXPECT_LT((opencv.project({0.3, -0.2, 1}) - Eigen::Vector2d(118.3427, 4.15101)).norm(), 1e-12);

  EXPECT_FALSE(simple_pinhole.has_distortion());
  EXPECT_FALSE(make_camera(1, ColmapCameraModel::kRadial, {100, 50, 40, 0, 0}).has_distortion());
  EXPECT_TRUE(radial.has_distortion());
  EXPECT_TRUE(make_camera(1, ColmapCameraModel::kOpenCV, {1, 1, 0, 0, 0, 0, 0, 1e-9}).has_distortion());
  EXPECT_THROW(make_camera(1, ColmapCameraModel::kOpenCV, {1, 1, 0, 0}).project({0, 0, 1}), InvalidArgument);
}

TEST(ColmapCamera, UnprojectInvertsProjectForEveryModel) {
  for (const ColmapCamera& camera : cameras_of_every_model()) {
    // Pixels over the whole image, corners included.
    for (double y = 0.0; y <= camera.height; y += camera.height / 6.0) {
      for (double x = 0.0; x <= camera.width; x += camera.width / 8.0) {
        const Eigen::Vector2d pixel(x, y);
        const Eigen::Vector3d ray = camera.unproject(pixel);
        EXPECT_EQ(ray.z(), 1.0);
        EXPECT_LT((camera.project(3.5 * ray) - pixel).norm(), 1e-9) << to_string(camera.model) << " at " << x << "," << y;
      }
    }
    // And points in front of the camera back to their rays.
    for (const Eigen::Vector3d& point : {Eigen::Vector3d(0.1, -0.2, 1.0), Eigen::Vector3d(-1.0, 0.7, 4.0)}) {
      const Eigen::Vector3d ray = camera.unproject(camera.project(point));
      EXPECT_LT((ray - point / point.z()).norm(), 1e-12) << to_string(camera.model);
    }
  }
}

TEST(ColmapCamera, PinholeUsesThisLibrarysPixelCentres) {
  const auto camera = make_camera(7, ColmapCameraModel::kSimpleRadial, {100, 60, 45, -0.12}, 120, 90);
  const PinholeCamera pinhole = camera.pinhole();
  EXPECT_EQ(pinhole.width, 120);
  EXPECT_EQ(pinhole.height, 90);
  EXPECT_EQ(pinhole.fx, 100.0f);
  EXPECT_EQ(pinhole.fy, 100.0f);
  EXPECT_EQ(pinhole.cx, 59.5f);
  EXPECT_EQ(pinhole.cy, 44.5f);
  // Undistorted, the two conventions differ by exactly the offset.
  const auto undistorted = make_camera(8, ColmapCameraModel::kPinhole, {100, 110, 60, 45});
  const Eigen::Vector3f point(0.3f, -0.2f, 2.0f);
  const Eigen::Vector2d colmap = undistorted.project(point.cast<double>());
  const Eigen::Vector2f library = undistorted.pinhole().project(point);
  EXPECT_NEAR(library.x(), colmap.x() - kColmapPixelOffset, 1e-4);
  EXPECT_NEAR(library.y(), colmap.y() - kColmapPixelOffset, 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Models

// A small consistent model: 2 cameras, 3 images (ids not in file order), 3 points.
ColmapModel small_model() {
  ColmapModel model;
  model.cameras[1] = make_camera(1, ColmapCameraModel::kPinhole, {500, 505, 320, 240}, 640, 480);
  model.cameras[3] = make_camera(3, ColmapCameraModel::kOpenCV, {400, 401, 300, 200, -0.1, 0.01, 1e-4, -2e-4}, 600, 400);
  const auto add_image = [&](std::uint32_t id, std::uint32_t camera, const std::string& name, double angle) {
    ColmapImage image;
    image.id = id;
    image.camera_id = camera;
    image.name = name;
    image.camera_from_world = rigid_from_rotation_vector(Eigen::Vector3d(0.1, angle, -0.05), Eigen::Vector3d(angle, 0.2, 3.0));
    model.images[id] = image;
  };
  add_image(5, 1, "a/view 5.png", 0.3);  // a name with a space
  add_image(2, 3, "view2.jpg", -0.2);
  add_image(9, 1, "view9.jpg", 0.1);
  model.images[5].points2d = {{{10.5, 20.25}, 100}, {{1.0 / 3.0, 7.0}, -1}, {{33.0, 44.0}, 200}};
  model.images[2].points2d = {{{100.0, 50.0}, 200}, {{5.0, 6.0}, 100}};
  // image 9 has no 2D points
  const auto add_point = [&](std::uint64_t id, Eigen::Vector3d xyz, std::vector<ColmapTrackElement> track) {
    ColmapPoint3D point;
    point.id = id;
    point.xyz = xyz;
    point.color = {static_cast<std::uint8_t>(id % 256), 7, 255};
    point.error = 0.25 * static_cast<double>(id % 7);
    point.track = std::move(track);
    model.points[id] = point;
  };
  add_point(100, {0.1, -0.2, 5.0}, {{5, 0}, {2, 1}});
  add_point(200, {1.0 / 7.0, 2.0, -3.5e-3}, {{2, 0}, {5, 2}});
  add_point(300, {0, 0, 1}, {});
  return model;
}

void expect_same_models(const ColmapModel& a, const ColmapModel& b, double rotation_tolerance = 1e-15) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (const auto& [id, camera] : a.cameras) {
    ASSERT_TRUE(b.cameras.contains(id)) << id;
    const ColmapCamera& other = b.cameras.at(id);
    EXPECT_EQ(camera.id, other.id);
    EXPECT_EQ(camera.model, other.model);
    EXPECT_EQ(camera.width, other.width);
    EXPECT_EQ(camera.height, other.height);
    EXPECT_EQ(camera.params, other.params);
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (const auto& [id, image] : a.images) {
    ASSERT_TRUE(b.images.contains(id)) << id;
    const ColmapImage& other = b.images.at(id);
    EXPECT_EQ(image.name, other.name);
    EXPECT_EQ(image.camera_id, other.camera_id);
    EXPECT_LT((image.camera_from_world.rotation() - other.camera_from_world.rotation()).cwiseAbs().maxCoeff(),
              rotation_tolerance);
    EXPECT_EQ(image.camera_from_world.translation(), other.camera_from_world.translation());
    ASSERT_EQ(image.points2d.size(), other.points2d.size());
    for (std::size_t i = 0; i < image.points2d.size(); ++i) {
      EXPECT_EQ(image.points2d[i].xy, other.points2d[i].xy);
      EXPECT_EQ(image.points2d[i].point3d_id, other.points2d[i].point3d_id);
    }
  }
  ASSERT_EQ(a.points.size(), b.points.size());
  for (const auto& [id, point] : a.points) {
    ASSERT_TRUE(b.points.contains(id)) << id;
    const ColmapPoint3D& other = b.points.at(id);
    EXPECT_EQ(point.xyz, other.xyz);
    EXPECT_EQ(point.color, other.color);
    EXPECT_EQ(point.error, other.error);
    ASSERT_EQ(point.track.size(), other.track.size());
    for (std::size_t e = 0; e < point.track.size(); ++e) {
      EXPECT_EQ(point.track[e].image_id, other.track[e].image_id);
      EXPECT_EQ(point.track[e].point2d_index, other.track[e].point2d_index);
    }
  }
}

// COLMAP's binary layout, written here independently of the reader (see colmap_binary.cpp's
// layout comment and COLMAP's documentation).
class BinaryWriter {
 public:
  template <typename T>
  BinaryWriter& put(T value) {
    const auto* bytes = reinterpret_cast<const char*>(&value);
    data.append(bytes, sizeof(T));
    return *this;
  }
  BinaryWriter& put_string(const std::string& text) {
    data += text;
    data += '\0';
    return *this;
  }
  std::string data;
};

std::string cameras_bin(const ColmapModel& model) {
  BinaryWriter out;
  out.put<std::uint64_t>(model.cameras.size());
  for (const auto& [id, camera] : model.cameras) {
    out.put<std::uint32_t>(id).put<std::int32_t>(static_cast<std::int32_t>(camera.model));
    out.put<std::uint64_t>(static_cast<std::uint64_t>(camera.width)).put<std::uint64_t>(static_cast<std::uint64_t>(camera.height));
    for (const double p : camera.params) out.put(p);
  }
  return out.data;
}

std::string images_bin(const ColmapModel& model) {
  BinaryWriter out;
  out.put<std::uint64_t>(model.images.size());
  for (const std::uint32_t id : model.ordered_image_ids()) {
    const ColmapImage& image = model.images.at(id);
    const Eigen::Quaterniond q(image.camera_from_world.rotation());
    out.put<std::uint32_t>(id).put(q.w()).put(q.x()).put(q.y()).put(q.z());
    const Eigen::Vector3d t = image.camera_from_world.translation();
    out.put(t.x()).put(t.y()).put(t.z()).put<std::uint32_t>(image.camera_id).put_string(image.name);
    out.put<std::uint64_t>(image.points2d.size());
    for (const ColmapPoint2D& point : image.points2d)
      out.put(point.xy.x()).put(point.xy.y()).put<std::uint64_t>(static_cast<std::uint64_t>(point.point3d_id));
  }
  return out.data;
}

std::string points_bin(const ColmapModel& model) {
  BinaryWriter out;
  out.put<std::uint64_t>(model.points.size());
  for (const auto& [id, point] : model.points) {
    out.put<std::uint64_t>(id).put(point.xyz.x()).put(point.xyz.y()).put(point.xyz.z());
    out.put(point.color.x()).put(point.color.y()).put(point.color.z()).put(point.error);
    out.put<std::uint64_t>(point.track.size());
    for (const ColmapTrackElement& element : point.track) out.put(element.image_id).put(element.point2d_index);
  }
  return out.data;
}

void write_binary(const fs::path& folder, const ColmapModel& model) {
  test::write_text(folder / "cameras.bin", cameras_bin(model));
  test::write_text(folder / "images.bin", images_bin(model));
  test::write_text(folder / "points3D.bin", points_bin(model));
}

// The model of small_model() as COLMAP would write it in text, by hand.
void write_small_text(const fs::path& folder) {
  test::write_text(folder / "cameras.txt",
                   "# Camera list with one line of data per camera:\n"
                   "1 PINHOLE 640 480 500 505 320 240\n"
                   "3 OPENCV 600 400 400 401 300 200 -0.1 0.01 1e-4 -2e-4\n");
  std::string images = "# Image list with two lines of data per image:\n";
  const ColmapModel model = small_model();
  for (const std::uint32_t id : {5u, 2u, 9u}) {
    const ColmapImage& image = model.images.at(id);
    const Eigen::Quaterniond q(image.camera_from_world.rotation());
    char header[512];
    const Eigen::Vector3d t = image.camera_from_world.translation();
    std::snprintf(header, sizeof(header), "%u %.17g %.17g %.17g %.17g %.17g %.17g %.17g %u %s\n", id, q.w(), q.x(),
                  q.y(), q.z(), t.x(), t.y(), t.z(), image.camera_id, image.name.c_str());
    images += header;
    for (const ColmapPoint2D& point : image.points2d) {
      char triple[128];
      std::snprintf(triple, sizeof(triple), "%.17g %.17g %lld ", point.xy.x(), point.xy.y(),
                    static_cast<long long>(point.point3d_id));
      images += triple;
    }
    images += "\n";
  }
  test::write_text(folder / "images.txt", images);
  test::write_text(folder / "points3D.txt",
                   "# 3D point list with one line of data per point:\n"
                   "100 0.1 -0.2 5 100 7 255 0.5 5 0 2 1\n"
                   "200 0.14285714285714285 2 -3.5e-3 200 7 255 1 2 0 5 2\n"
                   "300 0 0 1 44 7 255 1.5\n");
}

TEST(ColmapModel, ReadsHandWrittenText) {
  test::TempDir dir;
  write_small_text(dir.path());
  const ColmapModel model = read_colmap_model(dir.path());
  expect_same_models(model, small_model(), 1e-15);
  EXPECT_EQ(model.image_file_order, (std::vector<std::uint32_t>{5, 2, 9}));
  EXPECT_EQ(model.ordered_image_ids(), (std::vector<std::uint32_t>{5, 2, 9}));
  EXPECT_EQ(small_model().ordered_image_ids(), (std::vector<std::uint32_t>{2, 5, 9})) << "in memory: by id";
  ASSERT_NE(model.find_image("a/view 5.png"), nullptr);
  EXPECT_EQ(model.find_image("a/view 5.png")->id, 5u);
  EXPECT_EQ(model.find_image("nothere.png"), nullptr);
  // camera_from_world maps world to camera; the centre is -R^T t.
  const ColmapImage& image = model.images.at(2);
  const Eigen::Vector3d centre = -(image.camera_from_world.rotation().transpose() * image.camera_from_world.translation());
  EXPECT_LT((image.world_from_camera().translation() - centre).norm(), 1e-12);
  EXPECT_NO_THROW(model.check_consistency("model"));
}

TEST(ColmapModel, TextWriterRoundTripsExactly) {
  test::TempDir dir;
  const ColmapModel model = small_model();
  write_colmap_text(dir.path(), model);
  const ColmapModel back = read_colmap_model(dir.path());
  expect_same_models(back, model, 1e-15);
  EXPECT_EQ(back.image_file_order, (std::vector<std::uint32_t>{2, 5, 9}));

  std::ifstream in(dir / "images.txt");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("# Number of images: 3, mean observations per image: 1.3333333333333333"), std::string::npos)
      << text;
  EXPECT_NE(text.find("\n5 "), std::string::npos);
  EXPECT_NE(text.find(" 1 a/view 5.png\n10.5 20.25 100 0.3333333333333333 7 -1 33 44 200\n"), std::string::npos) << text;

  // Rewriting a model read from a file keeps its image order.
  write_colmap_text(dir / "again", back);
  EXPECT_EQ(read_colmap_model(dir / "again").image_file_order, (std::vector<std::uint32_t>{2, 5, 9}));
}

TEST(ColmapModel, BinaryAndTextGiveTheSameModel) {
  test::TempDir dir;
  write_small_text(dir / "text");
  ColmapModel expected = small_model();
  expected.image_file_order = {5, 2, 9};
  write_binary(dir / "bin", expected);
  const ColmapModel text = read_colmap_model(dir / "text");
  const ColmapModel binary = read_colmap_model(dir / "bin");
  expect_same_models(binary, text, 1e-15);
  expect_same_models(binary, expected, 1e-15);
  EXPECT_EQ(binary.image_file_order, text.image_file_order);

  // Binary is preferred when both are present.
  write_colmap_text(dir / "bin", ColmapModel{});
  EXPECT_EQ(read_colmap_model(dir / "bin").images.size(), 3u);
  fs::remove(dir / "bin" / "points3D.bin");
  EXPECT_EQ(read_colmap_model(dir / "bin").images.size(), 0u) << "an incomplete binary model falls back to text";
  fs::remove(dir / "bin" / "points3D.txt");
  expect_error<IoError>([&] { read_colmap_model(dir / "bin"); }, "no COLMAP model");
}

// Writes small_model() as text, replaces one line of one file, and expects a ParseError naming
// "file:line".
class ColmapTextErrors : public ::testing::Test {
 protected:
  void SetUp() override { write_small_text(dir_.path()); }

  // `reported` is the line the error names when it is not the replaced one.
  void expect_failure(const std::string& file, int line, const std::string& replacement, const std::string& part,
                      std::optional<int> reported = std::nullopt) {
    std::ifstream in(dir_ / file);
    std::vector<std::string> lines;
    for (std::string text; std::getline(in, text);) lines.push_back(text);
    in.close();
    ASSERT_LE(line, static_cast<int>(lines.size()));
    std::string text;
    for (int i = 0; i < static_cast<int>(lines.size()); ++i) text += (i + 1 == line ? replacement : lines[i]) + "\n";
    test::write_text(dir_ / file, text);
    expect_error<ParseError>([&] { read_colmap_model(dir_.path()); },
                             file + ":" + std::to_string(reported.value_or(line)) + ": " + part);
    SetUp();
  }

  test::TempDir dir_;
};

TEST_F(ColmapTextErrors, Cameras) {
  expect_failure("cameras.txt", 2, "1 OPENCV_FISHEYE 640 480 1 1 1 1 0 0 0 0", "unsupported camera model 'OPENCV_FISHEYE'");
  expect_failure("cameras.txt", 2, "1 PINHOLE 640 480 500 505 320", "PINHOLE has 4 parameters, found 3");
  expect_failure("cameras.txt", 2, "1 PINHOLE 640.5 480 500 505 320 240", "WIDTH must be an integer");
  expect_failure("cameras.txt", 2, "1 PINHOLE 640", "expected at least 4 fields");
  expect_failure("cameras.txt", 2, "1 PINHOLE 640 480 500 x 320 240", "PARAMS[1] must be a finite number");
  expect_failure("cameras.txt", 3, "1 PINHOLE 640 480 500 505 320 240", "duplicate CAMERA_ID 1");
  expect_failure("cameras.txt", 2, "1 PINHOLE 0 480 500 505 320 240", "camera 1: invalid size 0x480");
}

TEST_F(ColmapTextErrors, Images) {
  expect_failure("images.txt", 2, "5 1 0 0 0 1 2 3 1", "expected at least 10 fields");
  expect_failure("images.txt", 2, "5 0 0 0 0 1 2 3 1 a.png", "the quaternion QW QX QY QZ is zero");
  expect_failure("images.txt", 3, "10.5 20.25 100 1 7", "POINTS2D must be triples");
  expect_failure("images.txt", 3, "10.5 20.25 -2 1 7 -1 33 44 200", "POINT3D_ID must be -1 or a point id");
  expect_failure("images.txt", 3, "10.5 20.25 1.5 1 7 -1 33 44 200", "POINT3D_ID must be an integer");
  // A duplicated image id, reported at the second header.
  std::ifstream in(dir_ / "images.txt");
  std::vector<std::string> lines;
  for (std::string text; std::getline(in, text);) lines.push_back(text);
  in.close();
  std::string duplicate = lines[5];
  duplicate.replace(0, 1, "5");
  expect_failure("images.txt", 6, duplicate, "duplicate IMAGE_ID 5");
  // The last image's POINTS2D line is missing.
  test::write_text(dir_ / "images.txt", lines[0] + "\n" + lines[1] + "\n" + lines[2] + "\n" + lines[5] + "\n");
  expect_error<ParseError>([&] { read_colmap_model(dir_.path()); }, "images.txt:4: image 9 has no POINTS2D line");
}

TEST_F(ColmapTextErrors, Points) {
  expect_failure("points3D.txt", 2, "100 0.1 -0.2 5 100 7 255 0.5 5 0 2", "TRACK must be pairs");
  expect_failure("points3D.txt", 2, "100 0.1 -0.2 5 300 7 255 0.5 5 0 2 1", "R must be an integer in range");
  expect_failure("points3D.txt", 2, "100 0.1 -0.2", "expected at least 8 fields");
  expect_failure("points3D.txt", 4, "200 0 0 1 44 7 255 1.75", "duplicate POINT3D_ID 200");
}

TEST_F(ColmapTextErrors, ConsistencyFailuresNameTheRecordsLine) {
  expect_failure("images.txt", 2, "5 1 0 0 0 0.3 0.2 3 4 a/view 5.png", "image 5 (a/view 5.png): names unknown camera 4");
  // A 2D point is reported at its image's header line.
  expect_failure("images.txt", 3, "10.5 20.25 100 1 7 -1 33 44 201",
                 "image 5 (a/view 5.png): 2D point 2 names unknown 3D point 201", 2);
  const std::string point = "100 0.1 -0.2 5 100 7 255 0.5 ";
  expect_failure("points3D.txt", 2, point + "5 0 4 1",
                 "3D point 100: track element 1 (image 4, 2D point 1) names an unknown image");
  expect_failure("points3D.txt", 2, point + "5 0 2 7",
                 "3D point 100: track element 1 (image 2, 2D point 7) is out of range: the image has 2 2D points");
  expect_failure("points3D.txt", 2, point + "5 0 2 0",
                 "3D point 100: track element 1 (image 2, 2D point 0) names a 2D point of 3D point 200");
  expect_failure("points3D.txt", 2, point + "5 0 2 1 5 0",
                 "3D point 100: track element 2 (image 5, 2D point 0) is listed twice");
  // Image 2's 2D point 1 names point 100, whose track no longer lists it.
  std::ifstream in(dir_ / "points3D.txt");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  in.close();
  text.replace(text.find("100 0.1 -0.2 5 100 7 255 0.5 5 0 2 1"), 36, "100 0.1 -0.2 5 100 7 255 0.5 5 0");
  test::write_text(dir_ / "points3D.txt", text);
  expect_error<ParseError>([&] { read_colmap_model(dir_.path()); },
                           "images.txt:4: image 2 (view2.jpg): 2D point 1 names 3D point 100, whose track does not list it");
}

TEST(ColmapModel, CheckConsistencyAndWriterRejectBadModels) {
  ColmapModel model = small_model();
  EXPECT_NO_THROW(model.check_consistency("memory"));
  model.image_file_order = {5, 2};
  expect_error<ParseError>([&] { model.check_consistency("memory"); }, "memory: image_file_order does not list image 9");
  model.image_file_order = {5, 2, 9, 5};
  expect_error<ParseError>([&] { model.check_consistency("memory"); }, "lists image 5 twice");
  model.image_file_order = {5, 2, 8};
  expect_error<ParseError>([&] { model.check_consistency("memory"); }, "lists image 8, which does not exist");
  model.image_file_order.clear();
  model.cameras[1].params.pop_back();
  expect_error<ParseError>([&] { model.check_consistency("memory"); }, "memory: camera 1: PINHOLE has 4 parameters, found 3");

  test::TempDir dir;
  expect_error<InvalidArgument>([&] { write_colmap_text(dir.path(), model); }, "camera 1");
  EXPECT_TRUE(fs::is_empty(dir.path()));
  expect_error<IoError>([&] { read_colmap_model(dir / "nothere"); }, "no COLMAP model");
}

// Writes small_model() in binary with one file replaced by `bytes`, expects a ParseError.
void expect_binary_failure(const std::string& file, const std::string& bytes, const std::string& part) {
  test::TempDir dir;
  ColmapModel model = small_model();
  model.image_file_order = {5, 2, 9};
  write_binary(dir.path(), model);
  test::write_text(dir / file, bytes);
  expect_error<ParseError>([&] { read_colmap_model(dir.path()); }, file + ": " + part);
}

TEST(ColmapModel, MalformedBinaryFilesNameTheFileAndRecord) {
  const ColmapModel model = small_model();
  const std::string cameras = cameras_bin(model);
  expect_binary_failure("cameras.bin", "", "truncated: no record count");
  expect_binary_failure("cameras.bin", cameras.substr(0, cameras.size() - 3), "record 1: truncated");
  expect_binary_failure("cameras.bin", cameras + "x", "1 bytes after the last record");
  std::string bad_model = cameras;
  const std::int32_t fisheye = 5;
  std::memcpy(bad_model.data() + 8 + 4, &fisheye, 4);  // record 0's model id
  expect_binary_failure("cameras.bin", bad_model, "record 0: camera 1: unsupported camera model id 5");

  ColmapModel ordered = model;
  ordered.image_file_order = {5, 2, 9};
  std::string images = images_bin(ordered);
  // Record 0's point count (after id, 7 doubles, camera id and the name) made huge.
  const std::size_t count_at = 4 + 7 * 8 + 4 + std::string("a/view 5.png").size() + 1;
  std::string huge = images;
  const std::uint64_t many = std::uint64_t{1} << 60;
  std::memcpy(huge.data() + 8 + count_at, &many, 8);
  expect_binary_failure("images.bin", huge, "record 0: truncated: 1152921504606846976 2D points do not fit");
  const std::string name_start = images.substr(0, 8 + 4 + 7 * 8 + 4 + 3);
  expect_binary_failure("images.bin", name_start, "record 0: truncated: unterminated string");

  // A consistency failure names the record of the image at fault (file order 5, 2, 9).
  ColmapModel unknown_camera = ordered;
  unknown_camera.images[2].camera_id = 4;
  expect_binary_failure("images.bin", images_bin(unknown_camera), "record 1: image 2 (view2.jpg): names unknown camera 4");
  ColmapModel bad_track = ordered;
  bad_track.points[200].track[0].point2d_index = 9;
  expect_binary_failure("points3D.bin", points_bin(bad_track), "record 1: 3D point 200: track element 0");
  // Record 1's id (after the count and record 0: id, xyz, rgb, error, length, 2 elements) set
  // to record 0's.
  std::string duplicate = points_bin(ordered);
  const std::uint64_t first_id = 100;
  std::memcpy(duplicate.data() + 8 + (8 + 24 + 3 + 8 + 8 + 2 * 8), &first_id, 8);
  expect_binary_failure("points3D.bin", duplicate, "record 1: duplicate point3D id 100");
  // One point more announced than stored.
  std::string short_count = points_bin(ordered);
  const std::uint64_t four = 4;
  std::memcpy(short_count.data(), &four, 8);
  expect_binary_failure("points3D.bin", short_count, "record 3: truncated");
}

// ---------------------------------------------------------------------------------------------
// Dense points

// fused.ply exactly as COLMAP's fusion writes it, and its .vis file.
void write_fused(const fs::path& path, const std::vector<std::vector<std::uint32_t>>& visibility) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nend_header\n";
  BinaryWriter vertices;
  for (int i = 0; i < 3; ++i) {
    const float f = static_cast<float>(i);
    vertices.put(f).put(f + 0.5f).put(-f).put(0.0f).put(0.0f).put(1.0f);
    vertices.put<std::uint8_t>(static_cast<std::uint8_t>(10 * i)).put<std::uint8_t>(20).put<std::uint8_t>(255);
  }
  test::write_text(path, ply + vertices.data);
  BinaryWriter vis;
  vis.put<std::uint64_t>(visibility.size());
  for (const auto& images : visibility) {
    vis.put<std::uint32_t>(static_cast<std::uint32_t>(images.size()));
    for (const std::uint32_t index : images) vis.put(index);
  }
  test::write_text(fs::path(path.string() + ".vis"), vis.data);
}

TEST(ColmapDense, ReadsFusedPointsAndVisibility) {
  test::TempDir dir;
  write_fused(dir / "fused.ply", {{0, 2}, {}, {1, 0, 2}});
  const ColmapDensePoints points = read_colmap_fused(dir / "fused.ply");
  ASSERT_EQ(points.positions.size(), 3u);
  EXPECT_EQ(points.positions[2], Eigen::Vector3f(2.0f, 2.5f, -2.0f));
  ASSERT_EQ(points.normals.size(), 3u);
  EXPECT_EQ(points.normals[1], Eigen::Vector3f(0, 0, 1));
  ASSERT_EQ(points.colors.size(), 3u);
  EXPECT_EQ(points.colors[1], (Eigen::Matrix<std::uint8_t, 3, 1>(10, 20, 255)));
  EXPECT_EQ(points.visibility, (std::vector<std::vector<std::uint32_t>>{{0, 2}, {}, {1, 0, 2}}));

  // The indices count the workspace model's images in file order: 0 is image 5 here.
  ColmapModel workspace = small_model();
  workspace.image_file_order = {5, 2, 9};
  write_binary(dir / "sparse", workspace);
  const std::vector<std::uint32_t> ids = read_colmap_model(dir / "sparse").ordered_image_ids();
  EXPECT_EQ(ids[points.visibility[2][0]], 2u);
  EXPECT_EQ(ids[points.visibility[0][0]], 5u);

  fs::remove(dir / "fused.ply.vis");
  EXPECT_TRUE(read_colmap_fused(dir / "fused.ply").visibility.empty());
}

TEST(ColmapDense, MalformedVisibilityFilesNameTheFileAndPoint) {
  test::TempDir dir;
  const fs::path ply = dir / "fused.ply";
  const fs::path vis = dir / "fused.ply.vis";
  write_fused(ply, {{0}, {1}});
  expect_error<ParseError>([&] { read_colmap_fused(ply); }, "fused.ply.vis: lists 2 points, fused.ply has 3");
  write_fused(ply, {{0}, {1}, {2}});
  std::ifstream in(vis, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  in.close();
  test::write_text(vis, bytes.substr(0, bytes.size() - 2));
  expect_error<ParseError>([&] { read_colmap_fused(ply); }, "fused.ply.vis: point 2: truncated");
  test::write_text(vis, bytes + "xy");
  expect_error<ParseError>([&] { read_colmap_fused(ply); }, "fused.ply.vis: 2 bytes after the last record");
  std::string huge = bytes;
  const std::uint32_t many = 0xffffffffu;
  std::memcpy(huge.data() + 8, &many, 4);  // point 0's image count
  test::write_text(vis, huge);
  expect_error<ParseError>([&] { read_colmap_fused(ply); }, "fused.ply.vis: point 0: truncated: 4294967295 image indices");
  test::write_text(vis, "");
  expect_error<ParseError>([&] { read_colmap_fused(ply); }, "fused.ply.vis: truncated: no record count");
  expect_error<Error>([&] { read_colmap_fused(dir / "none.ply"); }, "none.ply");
}

// ---------------------------------------------------------------------------------------------
// Shared data

// COLMAP stores with each 3D point the mean reprojection error over its track, and
// `colmap model_analyzer` reports the mean of those. Recomputing them with this library's
// camera models is an independent check of the models, poses and 2D points.
struct Reprojection {
  std::size_t observations = 0;
  double mean_point_error = 0.0;     // recomputed per-point errors, averaged over points
  double worst_stored_difference = 0.0;  // largest |recomputed - stored| per-point error
};

// `scale(image_id)` multiplies each observation's error (1 for the model's own pixels).
template <typename Scale>
Reprojection reproject(const ColmapModel& model, Scale&& scale) {
  Reprojection out;
  for (const auto& [id, point] : model.points) {
    double sum = 0.0;
    for (const ColmapTrackElement& element : point.track) {
      const ColmapImage& image = model.images.at(element.image_id);
      const ColmapCamera& camera = model.cameras.at(image.camera_id);
      const Eigen::Vector2d projected = camera.project(image.camera_from_world * point.xyz);
      sum += scale(element.image_id) * (projected - image.points2d[element.point2d_index].xy).norm();
    }
    const double error = sum / static_cast<double>(point.track.size());
    out.observations += point.track.size();
    out.mean_point_error += error;
    out.worst_stored_difference = std::max(out.worst_stored_difference, std::abs(error - point.error));
  }
  out.mean_point_error /= static_cast<double>(model.points.size());
  return out;
}

Reprojection reproject(const ColmapModel& model) {
  return reproject(model, [](std::uint32_t) { return 1.0; });
}

TEST(ColmapSharedData, SynthFacadeTextModel) {
  const test::TestData data("synth-facade");
  if (!data) GTEST_SKIP() << data.missing();
  const ColmapModel model = read_colmap_model(*data / "sparse" / "0");
  ASSERT_EQ(model.cameras.size(), 1u);
  const ColmapCamera& camera = model.cameras.begin()->second;
  EXPECT_EQ(camera.model, ColmapCameraModel::kSimpleRadial);
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.params, (std::vector<double>{758.8714048726722, 320, 240, -0.0010014025408925386}));
  // COLMAP's principal point (320, 240) is the image centre: (319.5, 239.5) here, as rendered.
  EXPECT_EQ(camera.pinhole().cx, 319.5f);
  EXPECT_EQ(camera.pinhole().cy, 239.5f);
  EXPECT_EQ(model.images.size(), 25u);
  EXPECT_EQ(model.points.size(), 4767u);
  ASSERT_NE(model.find_image("view_00.png"), nullptr);
  // README / colmap_checks.json: mean track length 7.1843926998112018, mean reprojection error
  // 0.45684359731964375 px; every point's stored error is reproduced.
  const Reprojection reprojection = reproject(model);
  EXPECT_NEAR(static_cast<double>(reprojection.observations) / 4767.0, 7.1843926998112018, 1e-12);
  EXPECT_NEAR(reprojection.mean_point_error, 0.45684359731964375, 1e-9);
  EXPECT_LT(reprojection.worst_stored_difference, 1e-9);

  // The exact cameras: PINHOLE, images without 2D points (empty POINTS2D lines), no points.
  const ColmapModel exact = read_colmap_model(*data / "sparse_gt");
  EXPECT_EQ(exact.images.size(), 25u);
  EXPECT_TRUE(exact.points.empty());
  for (const auto& [id, image] : exact.images) EXPECT_TRUE(image.points2d.empty()) << id;
}

void check_statuette_counts(const ColmapModel& model, ColmapCameraModel camera_model) {
  // SOURCE.md: 23 cameras and images, 1443 points, 5931 observations.
  EXPECT_EQ(model.cameras.size(), 23u);
  for (const auto& [id, camera] : model.cameras) EXPECT_EQ(camera.model, camera_model);
  EXPECT_EQ(model.images.size(), 23u);
  EXPECT_EQ(model.points.size(), 1443u);
  ASSERT_NE(model.find_image("DSC_5283.jpg"), nullptr);
}

TEST(ColmapSharedData, StatuetteBinaryModels) {
  const test::TestData data("colmap-statuette");
  if (!data) GTEST_SKIP() << data.missing();
  const ColmapModel original = read_colmap_model(*data / "sparse" / "0");
  check_statuette_counts(original, ColmapCameraModel::kSimpleRadial);
  for (const auto& [id, camera] : original.cameras) {
    EXPECT_EQ(camera.width, 3031);
    EXPECT_EQ(camera.height, 2006);
  }
  // SOURCE.md: mean reprojection error 0.85 px (model_analyzer, the mean of the per-point
  // errors); each point's stored error is reproduced with the SIMPLE_RADIAL model.
  const Reprojection distorted = reproject(original);
  EXPECT_EQ(distorted.observations, 5931u);
  EXPECT_NEAR(distorted.mean_point_error, 0.85, 0.005);
  EXPECT_LT(distorted.worst_stored_difference, 1e-9);

  // The undistorted model shares poses and points; its stored errors are copies of the
  // original's, in original pixels, so its reprojection errors are compared after scaling
  // each by its image's original / undistorted focal length.
  const ColmapModel undistorted = read_colmap_model(*data / "dense" / "0" / "sparse");
  check_statuette_counts(undistorted, ColmapCameraModel::kPinhole);
  for (const auto& [id, camera] : undistorted.cameras) EXPECT_EQ(camera.width, 1000);
  EXPECT_EQ(undistorted.image_file_order, original.image_file_order);
  for (const auto& [id, image] : original.images)
    EXPECT_EQ(image.camera_from_world.matrix(), undistorted.images.at(id).camera_from_world.matrix()) << id;
  const Reprojection pinhole = reproject(undistorted, [&](std::uint32_t image_id) {
    return original.cameras.at(original.images.at(image_id).camera_id).params[0] /
           undistorted.cameras.at(undistorted.images.at(image_id).camera_id).params[0];
  });
  EXPECT_EQ(pinhole.observations, 5931u);
  EXPECT_NEAR(pinhole.mean_point_error, 0.85, 0.01);
}

}  // namespace
}  // namespace intrinsic::io
