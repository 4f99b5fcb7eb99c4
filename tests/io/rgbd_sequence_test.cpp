#include "intrinsic/io/rgbd_sequence.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "intrinsic/core/error.hpp"
#include "intrinsic/io/image_io.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 4;
constexpr int kHeight = 3;

// A colour image whose values identify frame `k`, and a depth map of k + 1 + x / 10 metres.
ImageF test_color(int k, int width = kWidth, int height = kHeight) {
  ImageF image(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c) image(x, y, c) = static_cast<float>((k * 7 + x + 2 * y + 3 * c) % 10) / 10.0f;
  return image;
}

ImageF test_depth(int k, int width = kWidth, int height = kHeight) {
  ImageF depth(width, height, 1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) depth(x, y) = static_cast<float>(k + 1) + 0.1f * static_cast<float>(x);
  depth(0, 0) = 0.0f;  // one invalid pixel
  return depth;
}

// Throws unless `call` throws E whose message contains `part`.
template <typename E, typename F>
void expect_error(F&& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "no exception; expected one naming '" << part << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "message: " << e.what();
  }
}

std::string camera_json(int width = kWidth, int height = kHeight) {
  return "{\"width\": " + std::to_string(width) + ", \"height\": " + std::to_string(height) +
         ", \"fx\": 500, \"fy\": 510.5, \"cx\": 1.5, \"cy\": 1.0, \"comment\": \"ignored\"}";
}

// A TUM folder with colour frames at `color_times` and depth frames at `depth_times`.
void write_tum(const fs::path& folder, const std::vector<std::string>& color_times,
               const std::vector<std::string>& depth_times, double depth_scale = 5000.0) {
  std::string rgb = "# color images\n# timestamp filename\n";
  for (std::size_t k = 0; k < color_times.size(); ++k) {
    write_png(folder / "rgb" / (color_times[k] + ".png"), test_color(static_cast<int>(k)));
    rgb += color_times[k] + " rgb/" + color_times[k] + ".png\n";
  }
  std::string depth = "# depth maps\n";
  for (std::size_t k = 0; k < depth_times.size(); ++k) {
    write_depth_png(folder / "depth" / (depth_times[k] + ".png"), test_depth(static_cast<int>(k)), depth_scale);
    depth += depth_times[k] + "\tdepth/" + depth_times[k] + ".png\r\n";  // tabs and CRLF are accepted
  }
  test::write_text(folder / "rgb.txt", rgb);
  test::write_text(folder / "depth.txt", depth);
}

std::vector<std::string> frame_names(const RgbdSequence& sequence) {
  std::vector<std::string> names;
  for (const RgbdFrameInfo& frame : sequence.frames()) names.push_back(frame.name);
  return names;
}

// ---------------------------------------------------------------------------------------------
// TUM

TEST(RgbdSequence, TumWithAssociationsLoadsFrames) {
  test::TempDir dir;
  write_tum(dir.path(), {"1.000000", "1.033333", "1.066667"}, {"1.000000", "1.033333", "1.066667"});
  test::write_text(dir / "associations.txt",
                   "1.000000 rgb/1.000000.png 1.000000 depth/1.000000.png\n"
                   "1.066667 rgb/1.066667.png 1.066667 depth/1.066667.png\n");
  test::write_text(dir / "camera.json", camera_json());
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  EXPECT_EQ(sequence.layout(), RgbdLayout::kTum);
  EXPECT_EQ(to_string(sequence.layout()), "tum");
  // associations.txt decides: the middle frame is not associated.
  ASSERT_EQ(sequence.size(), 2u);
  EXPECT_EQ(frame_names(sequence), (std::vector<std::string>{"1.000000", "1.066667"}));
  EXPECT_DOUBLE_EQ(sequence.frames()[1].timestamp, 1.066667);
  EXPECT_EQ(sequence.frames()[1].depth_path, dir / "depth/1.066667.png");
  EXPECT_FALSE(sequence.has_ground_truth());
  EXPECT_EQ(sequence.camera().width, kWidth);
  EXPECT_EQ(sequence.camera().fy, 510.5f);
  EXPECT_EQ(sequence.camera().cx, 1.5f);
  EXPECT_EQ(sequence.depth_scale(), 5000.0);

  const RgbdFrame frame = sequence.load(1);
  EXPECT_LT(test::max_abs_difference(frame.color, test_color(2)), 5e-3);  // 8-bit sRGB quantisation
  const ImageF depth = test_depth(2);
  ASSERT_TRUE(frame.depth.same_shape(depth));
  for (std::size_t i = 0; i < depth.size(); ++i)
    EXPECT_FLOAT_EQ(frame.depth.data()[i], static_cast<float>(std::lround(depth.data()[i] * 5000.0)) / 5000.0f);
  EXPECT_EQ(frame.depth(0, 0), 0.0f);
}

TEST(RgbdSequence, TumAssociatesNearestTimestampsOneToOneWithinTheGap) {
  test::TempDir dir;
  // 1.066 is 0.026 s from depth 1.040, which 1.033 takes (0.007 s); 1.200 is 0.05 s from 1.150;
  // 2.000 and 2.010 compete for 2.008, the closer (2.010) wins.
  write_tum(dir.path(), {"1.000", "1.033", "1.066", "1.200", "2.000", "2.010"}, {"1.004", "1.040", "1.150", "2.008"});
  test::write_text(dir / "camera.json", camera_json());
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  EXPECT_EQ(frame_names(sequence), (std::vector<std::string>{"1.000", "1.033", "2.010"}));
  EXPECT_EQ(sequence.frames()[0].depth_path, dir / "depth/1.004.png");
  EXPECT_EQ(sequence.frames()[1].depth_path, dir / "depth/1.040.png");
  EXPECT_EQ(sequence.frames()[2].depth_path, dir / "depth/2.008.png");

  RgbdSequenceOptions wide;
  wide.max_time_gap = 0.06;  // now 1.200 reaches 1.150; 1.066 still loses 1.040 to 1.033
  EXPECT_EQ(frame_names(RgbdSequence::open(dir.path(), wide)),
            (std::vector<std::string>{"1.000", "1.033", "1.200", "2.010"}));

  RgbdSequenceOptions narrow;
  narrow.max_time_gap = 0.001;
  expect_error<IoError>([&] { RgbdSequence::open(dir.path(), narrow); }, "within 0.001");
}

TEST(RgbdSequence, TumAssociationsWithDepthFirstAreRecognised) {
  test::TempDir dir;
  write_tum(dir.path(), {"1.0", "2.0"}, {"1.1", "2.1"});
  test::write_text(dir / "associations.txt", "1.1 depth/1.1.png 1.0 rgb/1.0.png\n2.1 depth/2.1.png 2.0 rgb/2.0.png\n");
  test::write_text(dir / "camera.json", camera_json());
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  ASSERT_EQ(sequence.size(), 2u);
  EXPECT_EQ(sequence.frames()[1].color_path, dir / "rgb/2.0.png");
  EXPECT_EQ(sequence.frames()[1].depth_path, dir / "depth/2.1.png");
  EXPECT_DOUBLE_EQ(sequence.frames()[1].timestamp, 2.0);
}

TEST(RgbdSequence, GroundTruthIsInterpolatedToFrameTimes) {
  test::TempDir dir;
  const std::vector<std::string> times = {"0.9", "1.025", "1.1", "1.5", "2.03"};
  write_tum(dir.path(), times, times);
  test::write_text(dir / "camera.json", camera_json());
  // Samples: identity at 1.0; 90 degrees about z and (1, 2, 3) at 1.1; the same at 2.0.
  const double h = std::sqrt(0.5);
  test::write_text(dir / "groundtruth.txt",
                   "# timestamp tx ty tz qx qy qz qw\n"
                   "1.1 1 2 3 0 0 " + std::to_string(h) + " " + std::to_string(h) + "\n"
                   "1.0 0 0 0 0 0 0 1\n"  // out of order: sorted by time
                   "2.0 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n");
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  ASSERT_EQ(sequence.size(), 5u);
  const auto& frames = sequence.frames();
  EXPECT_FALSE(frames[0].world_from_camera) << "0.1 s before the first sample";
  EXPECT_FALSE(frames[3].world_from_camera) << "0.4 s from the nearest sample";
  EXPECT_FALSE(sequence.has_ground_truth());

  // 1.025 is a quarter of the way from 1.0 to 1.1: translation (0.25, 0.5, 0.75), 22.5 degrees.
  ASSERT_TRUE(frames[1].world_from_camera);
  const Rigid3d& quarter = *frames[1].world_from_camera;
  EXPECT_LT((quarter.translation() - Eigen::Vector3d(0.25, 0.5, 0.75)).norm(), 1e-6);
  const Eigen::Quaterniond expected(std::cos(std::numbers::pi / 16), 0, 0, std::sin(std::numbers::pi / 16));
  EXPECT_LT(Eigen::Quaterniond(quarter.rotation()).angularDistance(expected), 1e-6);

  // 1.1 is a sample; 2.03 lies 0.03 s after the last one, within max_pose_gap.
  for (const std::size_t k : {std::size_t{2}, std::size_t{4}}) {
    ASSERT_TRUE(frames[k].world_from_camera) << k;
    EXPECT_LT((frames[k].world_from_camera->translation() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-6);
    EXPECT_NEAR((frames[k].world_from_camera->rotation() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
                0.0, 1e-6);
  }

  RgbdSequenceOptions strict;
  strict.max_pose_gap = 0.02;
  EXPECT_FALSE(RgbdSequence::open(dir.path(), strict).frames()[4].world_from_camera);
}

TEST(RgbdSequence, TumErrorsNameTheFileAndLine) {
  test::TempDir dir;
  write_tum(dir.path(), {"1.0", "2.0"}, {"1.0", "2.0"});
  test::write_text(dir / "camera.json", camera_json());
  ASSERT_EQ(RgbdSequence::open(dir.path()).size(), 2u);

  test::write_text(dir / "rgb.txt", "# c\n1.0 rgb/1.0.png\n2.0 rgb/missing.png\n");
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "rgb.txt:3: listed file");
  test::write_text(dir / "rgb.txt", "1.0 rgb/1.0.png\nabc rgb/2.0.png\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "rgb.txt:2: timestamp must be");
  test::write_text(dir / "rgb.txt", "1.0\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "rgb.txt:1: expected at least 2 fields");
  test::write_text(dir / "rgb.txt", "1.0 rgb/1.0.png\n");

  // Found by fuzz/: a name too long for the file system threw std::filesystem::filesystem_error.
  test::write_text(dir / "rgb.txt", "1.0 rgb/1.0.png\n2.0 rgb/" + std::string(300, 'a') + ".png\n");
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "rgb.txt:2: listed file");

  test::write_text(dir / "rgb.txt", "1.0 rgb/1.0.png\n2.0 rgb/missing.png\n");
  test::write_text(dir / "associations.txt", "1.0 rgb/1.0.png 1.0 depth/1.0.png\n");
  EXPECT_EQ(RgbdSequence::open(dir.path()).size(), 1u) << "with associations, only the associated files must exist";
  test::write_text(dir / "associations.txt", "1.0 rgb/1.0.png 1.0\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "associations.txt:1: expected 4 fields");
  test::write_text(dir / "associations.txt", "1.0 rgb/1.0.png 1.0 depth/nothere.png\n");
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "associations.txt:1: listed file");
  fs::remove(dir / "associations.txt");
  test::write_text(dir / "rgb.txt", "1.0 rgb/1.0.png\n");

  test::write_text(dir / "groundtruth.txt", "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 1\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "groundtruth.txt:2: expected 8 fields");
  fs::remove(dir / "groundtruth.txt");

  fs::remove(dir / "depth.txt");
  // rgb.txt alone is no TUM layout, and nothing else is there.
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "no RGB-D sequence found");
  test::write_text(dir / "associations.txt", "1.0 rgb/1.0.png 1.0 depth/1.0.png\n");
  EXPECT_EQ(RgbdSequence::open(dir.path()).size(), 1u) << "associations.txt alone suffices";
}

TEST(RgbdSequence, ImageSizesMustMatchTheCamera) {
  test::TempDir dir;
  write_tum(dir.path(), {"1.0", "2.0"}, {"1.0", "2.0"});
  test::write_text(dir / "camera.json", camera_json(8, 6));
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "rgb/1.0.png: image is 4x3, the camera is 8x6");

  // Without a size in camera.json the first colour image's is taken; a later odd frame fails on load.
  test::write_text(dir / "camera.json", "{\"fx\": 500, \"fy\": 500, \"cx\": 1.5, \"cy\": 1}");
  write_depth_png(dir / "depth/2.0.png", test_depth(0, 5, 3), 5000.0);
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  EXPECT_EQ(sequence.camera().width, kWidth);
  EXPECT_EQ(sequence.camera().height, kHeight);
  EXPECT_NO_THROW(sequence.load(0));
  expect_error<IoError>([&] { sequence.load(1); }, "depth/2.0.png: image is 5x3");
  expect_error<InvalidArgument>([&] { sequence.load(2); }, "out of range");
}

TEST(RgbdSequence, IntrinsicsFromOptionsOrParentOrMissing) {
  test::TempDir dir;
  const fs::path folder = dir / "seq";
  write_tum(folder, {"1.0"}, {"1.0"}, 1000.0);
  expect_error<IoError>([&] { RgbdSequence::open(folder); }, "no intrinsics");

  RgbdSequenceOptions options;
  options.camera = PinholeCamera{0, 0, 300.0f, 310.0f, 1.0f, 2.0f};  // size from the first image
  options.depth_scale = 1000.0;
  const RgbdSequence given = RgbdSequence::open(folder, options);
  EXPECT_EQ(given.camera().fx, 300.0f);
  EXPECT_EQ(given.camera().width, kWidth);
  EXPECT_EQ(given.depth_scale(), 1000.0);
  EXPECT_FLOAT_EQ(given.load(0).depth(3, 1), 1.3f);

  // camera.json in the parent folder, with its depth scale; explicit options still win.
  test::write_text(dir / "camera.json", "{\"width\": 4, \"height\": 3, \"fx\": 400, \"fy\": 400, \"cx\": 1.5, "
                                        "\"cy\": 1, \"depth_scale\": 1000}");
  const RgbdSequence from_parent = RgbdSequence::open(folder);
  EXPECT_EQ(from_parent.camera().fx, 400.0f);
  EXPECT_EQ(from_parent.depth_scale(), 1000.0);
  EXPECT_EQ(RgbdSequence::open(folder, options).camera().fx, 300.0f);

  options.depth_scale = -1.0;
  expect_error<InvalidArgument>([&] { RgbdSequence::open(folder, options); }, "depth_scale");
  options.depth_scale.reset();
  options.camera->fx = 0.0f;
  expect_error<InvalidArgument>([&] { RgbdSequence::open(folder, options); }, "camera.fx");
  options.camera->fx = 1.0f;
  options.camera->width = 4;  // height still 0
  expect_error<InvalidArgument>([&] { RgbdSequence::open(folder, options); }, "camera.width");
  RgbdSequenceOptions bad_gap;
  bad_gap.max_time_gap = -0.1;
  expect_error<InvalidArgument>([&] { bad_gap.validate(); }, "max_time_gap");
}

TEST(RgbdSequence, RestrictToKeepsARange) {
  test::TempDir dir;
  write_tum(dir.path(), {"1", "2", "3", "4"}, {"1", "2", "3", "4"});
  test::write_text(dir / "camera.json", camera_json());
  RgbdSequence sequence = RgbdSequence::open(dir.path());
  sequence.restrict_to(1, 3);
  EXPECT_EQ(frame_names(sequence), (std::vector<std::string>{"2", "3"}));
  EXPECT_LT(test::max_abs_difference(sequence.load(0).color, test_color(1)), 5e-3);
  EXPECT_THROW(sequence.restrict_to(1, 3), InvalidArgument);
  EXPECT_THROW(sequence.restrict_to(2, 1), InvalidArgument);
  sequence.restrict_to(2, 2);
  EXPECT_EQ(sequence.size(), 0u);
  EXPECT_FALSE(sequence.has_ground_truth());
}

// ---------------------------------------------------------------------------------------------
// Trajectory and camera files

TEST(TumTrajectory, ReadsAndRoundTripsExactly) {
  test::TempDir dir;
  test::write_text(dir / "t.txt", "# comment\n\n1700000000.033333 1 -2.5 3e-1 0 0 0.7071068 0.7071068\r\n"
                                  "  1700000000.066667\t0 0 0 0.5 0.5 0.5 0.5\n");
  const std::vector<TumPose> poses = read_tum_trajectory(dir / "t.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].timestamp, 1700000000.033333);
  EXPECT_EQ(poses[0].translation, Eigen::Vector3d(1, -2.5, 0.3));
  EXPECT_NEAR(poses[0].rotation.norm(), 1.0, 1e-15);
  EXPECT_NEAR(poses[0].rotation.z(), std::sqrt(0.5), 1e-7);
  EXPECT_EQ(poses[1].rotation.coeffs(), Eigen::Vector4d(0.5, 0.5, 0.5, 0.5));

  std::vector<TumPose> written = poses;
  written[1].translation = {0.1, 1.0 / 3.0, -7e-17};
  write_tum_trajectory(dir / "out.txt", written);
  const std::vector<TumPose> back = read_tum_trajectory(dir / "out.txt");
  ASSERT_EQ(back.size(), written.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].timestamp, written[i].timestamp);
    EXPECT_EQ(back[i].translation, written[i].translation);
    EXPECT_NEAR((back[i].rotation.coeffs() - written[i].rotation.coeffs()).norm(), 0.0, 1e-15);
  }
}

TEST(TumTrajectory, MalformedLinesNameFileAndLine) {
  test::TempDir dir;
  const auto check = [&](const std::string& text, const std::string& part) {
    test::write_text(dir / "t.txt", text);
    expect_error<ParseError>([&] { read_tum_trajectory(dir / "t.txt"); }, "t.txt:" + part);
  };
  check("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n", "2: expected 8 fields");
  check("1 0 0 0 0 0 0 1 5\n", "1: expected 8 fields");
  check("# x\n1 0 0 zero 0 0 0 1\n", "2: tz must be a finite number");
  check("1 0 0 0 0 0 0 2\n", "1: quaternion qx qy qz qw is not unit");
  check("1 nan 0 0 0 0 0 1\n", "1: tx must be a finite number");
  expect_error<IoError>([&] { read_tum_trajectory(dir / "none.txt"); }, "none.txt");
}

TEST(CameraJson, ReadsWritesAndRejectsMalformedFiles) {
  test::TempDir dir;
  const PinholeCamera camera{640, 480, 525.1f, 524.9f, 319.5f, 0.1f};
  write_camera_json(dir / "camera.json", camera, 5000.0);
  const CameraFile back = read_camera_json(dir / "camera.json");
  EXPECT_EQ(back.camera.width, 640);
  EXPECT_EQ(back.camera.height, 480);
  EXPECT_EQ(back.camera.fx, 525.1f);
  EXPECT_EQ(back.camera.fy, 524.9f);
  EXPECT_EQ(back.camera.cx, 319.5f);
  EXPECT_EQ(back.camera.cy, 0.1f);
  EXPECT_EQ(back.depth_scale, 5000.0);
  std::ifstream in(dir / "camera.json");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("\"cy\": 0.1"), std::string::npos) << "floats are written in their short form:\n" << text;
  write_camera_json(dir / "plain.json", camera);
  EXPECT_FALSE(read_camera_json(dir / "plain.json").depth_scale);
  EXPECT_THROW(write_camera_json(dir / "bad.json", PinholeCamera{}), InvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "bad.json"));

  const auto check = [&](const std::string& json, const std::string& part) {
    test::write_text(dir / "c.json", json);
    expect_error<ParseError>([&] { read_camera_json(dir / "c.json"); }, part);
  };
  check("{\"width\": 4, \"height\": 3, \"fy\": 1, \"cx\": 0, \"cy\": 0}", "c.json: missing \"fx\"");
  check("{\"fx\": \"500\", \"fy\": 1, \"cx\": 0, \"cy\": 0}", "c.json: \"fx\" must be a number");
  check("{\"fx\": -5, \"fy\": 1, \"cx\": 0, \"cy\": 0}", "c.json: camera.fx must be a positive number");
  check("{\"width\": 4.5, \"height\": 3, \"fx\": 1, \"fy\": 1, \"cx\": 0, \"cy\": 0}", "\"width\" must be a positive integer");
  check("{\"width\": 4, \"fx\": 1, \"fy\": 1, \"cx\": 0, \"cy\": 0}", "camera.width and .height");
  check("{\"fx\": 1, \"fy\": 1, \"cx\": 0, \"cy\": 0, \"depth_scale\": 0}", "depth_scale must be a positive");
  check("{\n  \"fx\": 1,\n  \"fy\": 1,,\n}", "c.json:3: invalid JSON");
  check("{\"fx\": 1e400, \"fy\": 1, \"cx\": 0, \"cy\": 0}", "c.json: invalid JSON");  // found by fuzz/
  check("[1, 2]", "c.json: expected a JSON object");
}

// ---------------------------------------------------------------------------------------------
// 7-Scenes and plain folders

std::string matrix_text(const Eigen::Matrix4d& m) {
  std::ostringstream out;
  out.precision(17);
  for (int r = 0; r < 4; ++r) out << m(r, 0) << "\t" << m(r, 1) << "\t" << m(r, 2) << "\t" << m(r, 3) << "\t\r\n";
  return out.str();
}

TEST(RgbdSequence, SevenScenesFramesPosesAndIntrinsics) {
  test::TempDir dir;
  const fs::path folder = dir / "seq-01";
  std::vector<Rigid3d> poses;
  for (int k = 0; k < 3; ++k) {
    const std::string name = "frame-" + std::string(k == 2 ? "000012" : k == 1 ? "000011" : "000010");
    write_png(folder / (name + ".color.png"), test_color(k));
    write_depth_png(folder / (name + ".depth.png"), test_depth(k), 1000.0);
    poses.push_back(rigid_from_rotation_vector(Eigen::Vector3d(0.1 * k, -0.2, 0.3), Eigen::Vector3d(k, 2, -1)));
    test::write_text(folder / (name + ".pose.txt"), matrix_text(poses.back().matrix()));
  }
  test::write_text(dir / "camera-intrinsics.txt", "585 0 320\n0 586 240\n0 0 1\n");
  const RgbdSequence sequence = RgbdSequence::open(folder);
  EXPECT_EQ(sequence.layout(), RgbdLayout::kSevenScenes);
  EXPECT_EQ(frame_names(sequence), (std::vector<std::string>{"frame-000010", "frame-000011", "frame-000012"}));
  EXPECT_EQ(sequence.frames()[2].timestamp, 12.0);
  EXPECT_EQ(sequence.camera().fx, 585.0f);
  EXPECT_EQ(sequence.camera().fy, 586.0f);
  EXPECT_EQ(sequence.camera().cx, 320.0f);
  EXPECT_EQ(sequence.camera().width, kWidth);
  EXPECT_EQ(sequence.depth_scale(), 1000.0);
  ASSERT_TRUE(sequence.has_ground_truth());
  for (int k = 0; k < 3; ++k)
    EXPECT_LT((sequence.frames()[k].world_from_camera->matrix() - poses[k].matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FLOAT_EQ(sequence.load(1).depth(2, 2), 2.2f);

  // A pose holding non-finite values (tracking lost) gives no pose; a missing pose file too.
  test::write_text(folder / "frame-000011.pose.txt", "nan nan nan nan\nnan nan nan nan\nnan nan nan nan\n0 0 0 1\n");
  fs::remove(folder / "frame-000012.pose.txt");
  const RgbdSequence partial = RgbdSequence::open(folder);
  EXPECT_TRUE(partial.frames()[0].world_from_camera);
  EXPECT_FALSE(partial.frames()[1].world_from_camera);
  EXPECT_FALSE(partial.frames()[2].world_from_camera);
  EXPECT_FALSE(partial.has_ground_truth());
}

TEST(RgbdSequence, SevenScenesErrorsNameTheFile) {
  test::TempDir dir;
  write_png(dir / "frame-000000.color.png", test_color(0));
  write_depth_png(dir / "frame-000000.depth.png", test_depth(0), 1000.0);
  test::write_text(dir / "camera-intrinsics.txt", "585 0 320\n0 585 240\n0 0 1\n");
  const auto check = [&](const std::string& pose, const std::string& part) {
    test::write_text(dir / "frame-000000.pose.txt", pose);
    expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, part);
  };
  check("1 0 0 0\n0 1 0\n0 0 1 0\n0 0 0 1\n", "frame-000000.pose.txt:2: expected 4 fields");
  check("1 0 0 0\n0 1 0 0\n0 0 1 0\n", "frame-000000.pose.txt: expected a 4x4 pose matrix, found 3 rows");
  check("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 1 1\n", "frame-000000.pose.txt:5: more than 4 rows");
  check("2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", "not a rigid transform");
  check("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 x 1\n", "frame-000000.pose.txt:4: not a number");
  test::write_text(dir / "frame-000000.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  ASSERT_NO_THROW(RgbdSequence::open(dir.path()));

  test::write_text(dir / "camera-intrinsics.txt", "585 0 320\n0 585 240\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "camera-intrinsics.txt: expected a 3x3");
  test::write_text(dir / "camera-intrinsics.txt", "585 1 320\n0 585 240\n0 0 1\n");
  expect_error<ParseError>([&] { RgbdSequence::open(dir.path()); }, "camera-intrinsics.txt: not a pinhole");
  test::write_text(dir / "camera-intrinsics.txt", "585 0 320\n0 585 240\n0 0 1\n");

  write_png(dir / "frame-000001.color.png", test_color(1));
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "frame-000001.depth.png: missing depth image");
}

TEST(RgbdSequence, PlainFoldersPairByStemInNumericOrder) {
  test::TempDir dir;
  for (const int k : {10, 2, 0, 1}) {
    write_png(dir / "color" / (std::to_string(k) + ".png"), test_color(k));
    write_depth_png(dir / "depth" / (std::to_string(k) + ".png"), test_depth(k), 1000.0);
  }
  write_depth_png(dir / "depth" / "99.png", test_depth(0), 1000.0);  // depth without colour: ignored
  test::write_text(dir / "camera.json", camera_json());
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  EXPECT_EQ(sequence.layout(), RgbdLayout::kFolders);
  EXPECT_EQ(frame_names(sequence), (std::vector<std::string>{"0", "1", "2", "10"}));
  EXPECT_EQ(sequence.frames()[3].timestamp, 10.0);
  EXPECT_EQ(sequence.depth_scale(), 1000.0);
  EXPECT_LT(test::max_abs_difference(sequence.load(3).color, test_color(10)), 5e-3);
  EXPECT_FLOAT_EQ(sequence.load(3).depth(1, 0), 11.1f);

  // Non-numeric stems: name order, positions as time stamps.
  test::TempDir named;
  for (const std::string stem : {"b", "a"}) {
    write_png(named / "color" / (stem + ".png"), test_color(0));
    write_depth_png(named / "depth" / (stem + ".png"), test_depth(0), 1000.0);
  }
  test::write_text(named / "camera.json", camera_json());
  const RgbdSequence by_name = RgbdSequence::open(named.path());
  EXPECT_EQ(frame_names(by_name), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(by_name.frames()[1].timestamp, 1.0);

  write_png(dir / "color" / "3.png", test_color(3));
  expect_error<IoError>([&] { RgbdSequence::open(dir.path()); }, "3.png: no depth image with the stem '3'");
}

TEST(RgbdSequence, GreyColourIsRepeatedAndEmptyFolderIsAnError) {
  test::TempDir dir;
  ImageF grey(kWidth, kHeight, 1, 0.5f);
  write_png(dir / "color" / "0.png", grey);
  write_depth_png(dir / "depth" / "0.png", test_depth(0), 1000.0);
  test::write_text(dir / "camera.json", camera_json());
  const RgbdFrame frame = RgbdSequence::open(dir.path()).load(0);
  ASSERT_EQ(frame.color.channels(), 3);
  EXPECT_NEAR(frame.color(1, 1, 0), 0.5f, 5e-3);
  EXPECT_EQ(frame.color(1, 1, 0), frame.color(1, 1, 2));

  test::TempDir empty;
  expect_error<IoError>([&] { RgbdSequence::open(empty.path()); }, "no RGB-D sequence found");
  expect_error<IoError>([&] { RgbdSequence::open(empty / "nothere"); }, "not a folder");
  fs::create_directories(empty / "color");
  fs::create_directories(empty / "depth");
  expect_error<IoError>([&] { RgbdSequence::open(empty.path()); }, "no frames");
}

// Float frames (EXR) may hold NaN or infinite values: colour pixels are read as black, depth
// values as invalid, and the frame counts both (negative depth is invalid but finite).
TEST(RgbdSequence, NonFinitePixelsAreCountedAndReadAsBlackOrInvalid) {
  test::TempDir dir;
  ImageF color = test_color(0);
  color(1, 0, 2) = std::numeric_limits<float>::quiet_NaN();
  color(2, 1, 0) = std::numeric_limits<float>::infinity();
  ImageF depth = test_depth(0);
  depth(0, 0) = std::numeric_limits<float>::quiet_NaN();
  depth(1, 1) = -std::numeric_limits<float>::infinity();
  depth(2, 0) = -1.0f;
  write_exr(dir / "color" / "0.exr", color, {}, false);
  write_exr(dir / "depth" / "0.exr", depth, {}, false);
  test::write_text(dir / "camera.json", camera_json());
  const RgbdSequence sequence = RgbdSequence::open(dir.path());
  const RgbdFrame frame = sequence.load(0);
  EXPECT_EQ(frame.non_finite_pixels, 4);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(frame.color(1, 0, c), 0.0f);
  EXPECT_EQ(frame.color(2, 1, 1), 0.0f);
  EXPECT_EQ(frame.color(0, 0, 0), color(0, 0, 0));
  EXPECT_EQ(frame.depth(0, 0), 0.0f);
  EXPECT_EQ(frame.depth(1, 1), 0.0f);
  EXPECT_EQ(frame.depth(2, 0), 0.0f);
  EXPECT_EQ(frame.depth(1, 0), depth(1, 0));
  std::int64_t non_finite_depth = -1;
  sequence.load_depth(0, &non_finite_depth);
  EXPECT_EQ(non_finite_depth, 2);
}

// ---------------------------------------------------------------------------------------------
// Shared data

TEST(RgbdSequenceSharedData, SynthRoomOpensAsTumWithGroundTruth) {
  const test::TestData folder("synth-room");
  if (!folder) GTEST_SKIP() << folder.missing();
  const RgbdSequence sequence = RgbdSequence::open(*folder);
  EXPECT_EQ(sequence.layout(), RgbdLayout::kTum);
  ASSERT_EQ(sequence.size(), 40u);
  EXPECT_EQ(sequence.camera().width, 640);
  EXPECT_EQ(sequence.camera().fx, 525.0f);
  EXPECT_EQ(sequence.camera().cy, 239.5f);
  EXPECT_EQ(sequence.depth_scale(), 5000.0);
  ASSERT_TRUE(sequence.has_ground_truth());

  // Each frame's pose is the groundtruth.txt line of its time stamp, parsed here on its own.
  std::ifstream in(*folder / "groundtruth.txt");
  std::string line;
  std::size_t matched = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string stamp;
    double tx, ty, tz, qx, qy, qz, qw;
    fields >> stamp >> tx >> ty >> tz >> qx >> qy >> qz >> qw;
    for (const RgbdFrameInfo& frame : sequence.frames()) {
      if (frame.name != stamp) continue;
      ++matched;
      EXPECT_LT((frame.world_from_camera->translation() - Eigen::Vector3d(tx, ty, tz)).norm(), 1e-12) << stamp;
      const Eigen::Quaterniond q(frame.world_from_camera->rotation());
      EXPECT_LT(q.angularDistance(Eigen::Quaterniond(qw, qx, qy, qz).normalized()), 1e-7) << stamp;
    }
  }
  EXPECT_EQ(matched, 40u);

  const RgbdFrame frame = sequence.load(0);
  EXPECT_EQ(frame.color.channels(), 3);
  const ImageU16 raw = read_image_u16(sequence.frames()[0].depth_path);
  EXPECT_FLOAT_EQ(frame.depth(320, 240), static_cast<float>(raw(320, 240) / 5000.0));
  EXPECT_GT(frame.depth(320, 240), 0.5f);
}

TEST(RgbdSequenceSharedData, SevenScenesFramesAndPoses) {
  const test::TestData data("7scenes-tsdf-fusion");
  if (!data) GTEST_SKIP() << data.missing();
  const RgbdSequence sequence = RgbdSequence::open(*data / "rgbd-frames");
  EXPECT_EQ(sequence.layout(), RgbdLayout::kSevenScenes);
  ASSERT_EQ(sequence.size(), 30u);
  EXPECT_EQ(sequence.frames().front().name, "frame-000150");
  EXPECT_EQ(sequence.frames().back().timestamp, 179.0);
  EXPECT_EQ(sequence.camera().fx, 585.0f);
  EXPECT_EQ(sequence.camera().cx, 320.0f);
  EXPECT_EQ(sequence.camera().width, 640);
  EXPECT_EQ(sequence.camera().height, 480);
  EXPECT_EQ(sequence.depth_scale(), 1000.0);
  ASSERT_TRUE(sequence.has_ground_truth());
  // frame-000150.pose.txt, first and last rows as written in the file. Its rotation is
  // orthonormal only to ~5e-5 (tracking accumulated in float); the reader snaps it to the
  // nearest rotation.
  const Eigen::Matrix4d m = sequence.frames().front().world_from_camera->matrix();
  EXPECT_NEAR(m(0, 0), 7.0352107e-001, 1e-4);
  EXPECT_NEAR(m(0, 1), 3.1905547e-001, 1e-4);
  EXPECT_NEAR(m(0, 2), -6.3492483e-001, 1e-4);
  EXPECT_NEAR(m(0, 3), -9.1287065e-001, 1e-12);
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(m.row(3), Eigen::RowVector4d(0, 0, 0, 1));

  const RgbdFrame frame = sequence.load(0);
  EXPECT_EQ(frame.color.channels(), 3);
  std::vector<float> valid;
  for (const float z : frame.depth.values())
    if (z > 0.0f) valid.push_back(z);
  ASSERT_GT(valid.size(), frame.depth.size() / 2);
  std::nth_element(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(valid.size() / 2), valid.end());
  const float median = valid[valid.size() / 2];
  EXPECT_GT(median, 0.5f);  // SOURCE.md: valid range 0.5-2.9 m, median about 1.8 m
  EXPECT_LT(median, 2.9f);
}

}  // namespace
}  // namespace intrinsic::io
