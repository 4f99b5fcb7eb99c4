// End-to-end runs of the intrinsic-image tool on images the test writes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

#include <cmath>
#include <filesystem>
#include <limits>

#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "support/test_support.hpp"

namespace intrinsic {
namespace {

namespace fs = std::filesystem;
using test::ToolRun;

// Two reflectance patches (left reddish, right greenish) under light that rises smoothly
// from left to right, as a linear image.
ImageF two_patches_under_a_ramp(int w, int h) {
  ImageF image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float light = 0.4f + 0.5f * static_cast<float>(x) / static_cast<float>(w - 1);
      const bool left = x < w / 2;
      const float albedo[3] = {left ? 0.8f : 0.3f, left ? 0.3f : 0.7f, 0.2f};
      for (int c = 0; c < 3; ++c) image(x, y, c) = albedo[c] * light;
    }
  return image;
}

class IntrinsicImageTool : public ::testing::Test {
 protected:
  ToolRun run(const std::string& arguments) { return test::run_tool(INTRINSIC_IMAGE_TOOL, arguments, dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  test::TempDir dir_;
};

TEST_F(IntrinsicImageTool, WritesLayersWhoseProductIsTheInput) {
  const ImageF input = two_patches_under_a_ramp(40, 30);
  io::write_exr(dir_ / "in.exr", input);
  const ToolRun r = run(path("in.exr") + " -o " + path("out.exr") + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  const io::IntrinsicLayers layers = io::read_layers(dir_ / "out.exr");
  ASSERT_TRUE(layers.input.same_shape(input));
  EXPECT_LT(test::max_abs_difference(layers.input, input), 1e-3);
  EXPECT_EQ(layers.metadata.at("method"), "meka");
  // The solver fits i = r + s closely (E_fit is the only term pulling away from the priors);
  // in the file, up to half-float rounding of both layers.
  double worst = 0.0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(std::log(static_cast<double>(layers.albedo(x, y, c)) * layers.shading(x, y, c)) -
                                         std::log(input(x, y, c))));
  EXPECT_LT(worst, 0.05);
  for (const char* preview : {"out.albedo.png", "out.shading.png", "out.input.png"})
    EXPECT_TRUE(fs::exists(dir_ / preview)) << preview;
}

TEST_F(IntrinsicImageTool, EveryMethodSeparatesTheRampFromThePatches) {
  io::write_exr(dir_ / "in.exr", two_patches_under_a_ramp(40, 30));
  for (const std::string method : {"meka", "retinex"}) {
    const ToolRun r = run(path("in.exr") + " -o " + path(method + ".exr") + " --method " + method + " --threads 1");
    ASSERT_EQ(r.status, 0) << method << ": " << r.err;
    const io::IntrinsicLayers layers = io::read_layers(dir_ / (method + ".exr"));
    // Inside the left patch the true albedo is constant while the light rises by 60%: the
    // recovered albedo must vary much less than the input does.
    const float input_rise = layers.input(18, 15, 0) / layers.input(1, 15, 0);
    const float albedo_rise = layers.albedo(18, 15, 0) / layers.albedo(1, 15, 0);
    EXPECT_GT(input_rise, 1.5f);
    EXPECT_LT(std::abs(albedo_rise - 1.0f), 0.1f) << method;
  }
}

TEST_F(IntrinsicImageTool, MaskedOutPixelsKeepTheInputAsAlbedoUnderUnitShading) {
  const ImageF input = two_patches_under_a_ramp(40, 30);
  io::write_exr(dir_ / "in.exr", input);
  ImageF mask(40, 30, 1, 1.0f);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 8; ++x) mask(x, y, 0) = 0.0f;
  io::write_png(dir_ / "mask.png", mask);
  const ToolRun r = run(path("in.exr") + " -o " + path("out.exr") + " --mask " + path("mask.png") + " --preview " +
                        path("strip.png") + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  const io::IntrinsicLayers layers = io::read_layers(dir_ / "out.exr");
  ASSERT_FALSE(layers.mask.empty());
  EXPECT_EQ(layers.mask(3, 10, 0), 0.0f);
  EXPECT_EQ(layers.mask(30, 10, 0), 1.0f);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(layers.albedo(3, 10, c), input(3, 10, c), 1e-3);
    EXPECT_EQ(layers.shading(3, 10, c), 1.0f);
  }
  // The strip's shading is scaled as the shading preview is: over the masked-in pixels.
  const ImageF strip = io::read_rgb(dir_ / "strip.png");
  const ImageF preview = io::read_rgb(dir_ / "out.shading.png");
  ASSERT_EQ(strip.width(), 3 * 40);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(strip(80 + x, y, c), preview(x, y, c)) << x << "," << y;
}

TEST_F(IntrinsicImageTool, ConstantShadingStrokeFlattensTheShadingUnderIt) {
  io::write_exr(dir_ / "in.exr", two_patches_under_a_ramp(40, 30));
  // A stroke across the right patch, where the light still rises by about a quarter.
  test::write_text(dir_ / "strokes.json",
                   R"({"version": 1, "strokes": [{"type": "constant_shading", "radius_px": 3, "points": [[23, 15], [37, 15]]}]})");
  const ToolRun r = run(path("in.exr") + " -o " + path("out.exr") + " --strokes " + path("strokes.json") +
                        " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  const io::IntrinsicLayers layers = io::read_layers(dir_ / "out.exr");
  ASSERT_FALSE(layers.stroke_id.empty());
  EXPECT_EQ(layers.stroke_id(30, 15, 0), 1);
  EXPECT_EQ(layers.stroke_id(5, 5, 0), 0);
  EXPECT_NEAR(layers.shading(23, 15, 0) / layers.shading(37, 15, 0), 1.0f, 0.01f);
}

TEST_F(IntrinsicImageTool, FillStrokeGrowsOverItsPatch) {
  io::write_exr(dir_ / "in.exr", two_patches_under_a_ramp(40, 30));
  // A constant-reflectance dot in the left patch, asking to fill.
  test::write_text(dir_ / "strokes.json",
                   R"({"version": 1, "strokes": [{"type": "constant_reflectance", "fill": true, "radius_px": 2, "points": [[10, 15]]}]})");
  auto covered = [&](const std::string& extra, std::size_t& left, std::size_t& right) {
    const ToolRun r = run(path("in.exr") + " -o " + path("out.exr") + " --strokes " + path("strokes.json") +
                          " --threads 1" + extra);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("fill: "), std::string::npos) << r.out;
    const io::IntrinsicLayers layers = io::read_layers(dir_ / "out.exr");
    ASSERT_FALSE(layers.stroke_id.empty());
    left = right = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x)
        if (layers.stroke_id(x, y, 0) == 1) ++(x < 20 ? left : right);
  };
  std::size_t left = 0, right = 0;
  covered("", left, right);
  EXPECT_GE(left, 20u * 30u * 9u / 10u);  // the patch, up to its edge
  EXPECT_EQ(right, 0u);
  // A tiny epsilon keeps the stroke near its dot (9 pixels within 2 px of it).
  covered(" --fill-epsilon 0.0001", left, right);
  EXPECT_LT(left, 100u);
  EXPECT_GE(left, 9u);
  EXPECT_EQ(right, 0u);
}

TEST_F(IntrinsicImageTool, FolderInputGivesOneExrPerImage) {
  fs::create_directories(dir_ / "in");
  io::write_png(dir_ / "in" / "a.png", two_patches_under_a_ramp(32, 24));
  io::write_png(dir_ / "in" / "b.png", two_patches_under_a_ramp(32, 24));
  test::write_text(dir_ / "in" / "notes.txt", "not an image");
  const ToolRun r = run(path("in") + " -o " + path("out") + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "a.exr"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "b.exr"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "notes.exr"));
  EXPECT_NE(r.out.find("2 of 2 images"), std::string::npos) << r.out;
}

// A folder run stopped by a real Ctrl-C (SIGINT) partway leaves only whole files, and --resume
// then decomposes just the images without complete outputs.
TEST_F(IntrinsicImageTool, AnInterruptedFolderRunLeavesWholeFilesAndResumes) {
  constexpr int kImages = 40;
  fs::create_directories(dir_ / "in");
  for (int k = 0; k < kImages; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "img%02d.png", k);
    io::write_png(dir_ / "in" / name, two_patches_under_a_ramp(160, 120));
  }
  const std::string out = path("out");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(INTRINSIC_IMAGE_TOOL, INTRINSIC_IMAGE_TOOL, path("in").c_str(), "-o", out.c_str(), "--threads", "1",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto exrs = [&] {
    int count = 0;
    if (fs::exists(out))
      for (const auto& entry : fs::directory_iterator(out))  // not the hidden temporaries
        count += entry.path().extension() == ".exr" && !entry.path().filename().string().starts_with(".");
    return count;
  };
  // Stop it once a few images are done, far from the end.
  for (int waited = 0; exrs() < 3 && waited < 60000; waited += 5) ::usleep(5000);
  ::kill(child, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << "the run ended before the signal";
  const int done = exrs();
  ASSERT_GE(done, 3);
  ASSERT_LT(done, kImages);
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    EXPECT_FALSE(name.starts_with(".")) << "a temporary was left: " << name;
    if (entry.path().extension() == ".exr") EXPECT_NO_THROW(io::read_layers(entry.path())) << name;
    if (entry.path().extension() == ".png") EXPECT_NO_THROW(io::read_rgb(entry.path())) << name;
  }

  // Complete: the EXR and its three previews (an EXR left without them is done again).
  int complete = 0;
  for (const auto& entry : fs::directory_iterator(out)) {
    if (entry.path().extension() != ".exr") continue;
    const std::string stem = (fs::path(out) / entry.path().stem()).string();
    complete += fs::exists(stem + ".input.png") && fs::exists(stem + ".albedo.png") && fs::exists(stem + ".shading.png");
  }
  const fs::file_time_type first_written = fs::last_write_time(dir_ / "out" / "img00.exr");
  const ToolRun resumed = run(path("in") + " -o " + out + " --resume --threads 2");
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(exrs(), kImages);
  EXPECT_EQ(fs::last_write_time(dir_ / "out" / "img00.exr"), first_written);  // not written again
  EXPECT_NE(resumed.out.find(std::to_string(kImages - complete) + " of " + std::to_string(kImages) +
                             " images decomposed into " + out + ", " + std::to_string(complete) + " already complete"),
            std::string::npos)
      << resumed.out;
}

TEST_F(IntrinsicImageTool, NonFinitePixelsAreCountedAndReadAsBlack) {
  ImageF input = two_patches_under_a_ramp(40, 30);
  input(5, 5, 0) = std::numeric_limits<float>::quiet_NaN();
  input(20, 9, 2) = std::numeric_limits<float>::infinity();
  io::write_exr(dir_ / "in.exr", input);
  const ToolRun r = run(path("in.exr") + " -o " + path("out.exr") + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + path("in.exr") + ": 2 pixels with a NaN or infinite channel, read as black"),
            std::string::npos)
      << r.err;
  EXPECT_NO_THROW(io::read_layers(dir_ / "out.exr"));  // which rejects non-finite values
}

TEST_F(IntrinsicImageTool, BlackAndSaturatedPixelsGiveFiniteLayers) {
  ImageF input = two_patches_under_a_ramp(40, 30);
  for (int y = 0; y < 30; ++y)
    for (int c = 0; c < 3; ++c) {
      input(0, y, c) = 0.0f;    // a black column (a masked background)
      input(39, y, c) = 1.0f;   // a clipped column
    }
  io::write_png(dir_ / "in.png", input);
  const ToolRun r = run(path("in.png") + " -o " + path("out.exr") + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  // read_layers rejects any non-finite value.
  const io::IntrinsicLayers layers = io::read_layers(dir_ / "out.exr");
  EXPECT_GE(layers.albedo(0, 10, 0), 0.0f);
}

TEST_F(IntrinsicImageTool, BadInputsFailWithTheirNameAndLeaveNoOutput) {
  io::write_exr(dir_ / "in.exr", two_patches_under_a_ramp(40, 30));

  ToolRun r = run(path("missing.png") + " -o " + path("out.exr"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;

  test::write_text(dir_ / "bad.json", R"({"version": 1, "strokes": [{"type": "sparkle", "points": [[1, 1]]}]})");
  r = run(path("in.exr") + " -o " + path("out.exr") + " --strokes " + path("bad.json"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;

  io::write_png(dir_ / "small_mask.png", ImageF(10, 10, 1, 1.0f));
  r = run(path("in.exr") + " -o " + path("out.exr") + " --mask " + path("small_mask.png"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("small_mask.png"), std::string::npos) << r.err;

  test::write_text(dir_ / "truncated.png", "\x89PNG\r\n\x1a\n");
  r = run(path("truncated.png") + " -o " + path("out.exr"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("truncated.png"), std::string::npos) << r.err;

  EXPECT_FALSE(fs::exists(dir_ / "out.exr"));
}

TEST_F(IntrinsicImageTool, HelpNamesTheOptions) {
  const ToolRun r = run("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* option : {"--strokes", "--scribbles", "--mask", "--method", "--preview", "--threads", "--levels",
                             "--fill-epsilon"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
}

}  // namespace
}  // namespace intrinsic
