// End-to-end runs of the intrinsic-collection tool on a collection the test writes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "collection/scene_fixture.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "support/test_support.hpp"

namespace intrinsic::collection {
namespace {

using intrinsic::test::TempDir;

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int run(const TempDir& dir, const std::string& arguments, std::string* err = nullptr) {
  const std::string command = std::string(INTRINSIC_COLLECTION_TOOL) + " " + arguments + " > " +
                              (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  const int status = std::system(command.c_str());
  if (err) *err = read_text(dir / "stderr");
  return status;
}

// Photos (linear EXR) and the exact text model of a small rendered collection.
void write_collection(const TempDir& dir) {
  const auto rendered = test::render_collection({.photos = 6, .width = 48, .height = 36, .focal = 40.0f});
  std::filesystem::create_directories(dir / "images");
  for (const CollectionPhoto& photo : rendered.photos) io::write_exr(dir / "images" / photo.name, photo.radiance, {}, false);
  io::write_colmap_text(dir / "model", test::colmap_model(rendered));
}

TEST(IntrinsicCollectionTool, WritesLayersPreviewsAndTheReport) {
  TempDir dir;
  write_collection(dir);
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string();
  std::string err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "out").string() + " --decompose photo_1.exr,photo_4.exr --threads 2", &err), 0)
      << err;
  for (const std::string stem : {"photo_1", "photo_4"}) {
    const io::IntrinsicLayers layers = io::read_layers(dir / "out" / (stem + ".exr"));
    EXPECT_EQ(layers.albedo.width(), 48);
    EXPECT_EQ(layers.shading.channels(), 3);
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / (stem + ".albedo.png")));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "photo_0.exr"));
  const nlohmann::json report = nlohmann::json::parse(read_text(dir / "out" / "report.json"));
  EXPECT_EQ(report["table1"]["Nd"], 2);
  EXPECT_EQ(report["table1"]["Nr"], 6);
  for (const char* key : {"Prec", "Psel", "Ccand", "Cpair", "Ccoher"}) EXPECT_GT(report["table1"][key].get<int>(), 0) << key;
  EXPECT_EQ(report["energy_per_sweep"].size(), 5u);
  EXPECT_TRUE(report["seconds"].contains("pair sampling"));
  EXPECT_TRUE(report["seconds"].contains("total"));
  EXPECT_EQ(report["termination"]["type"], "convergence");
}

TEST(IntrinsicCollectionTool, AMemoryBoundPastIsAnErrorBeforeAnythingIsWritten) {
  TempDir dir;
  write_collection(dir);
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string() +
                           " --decompose photo_2.exr --solver cholmod";
  std::string err;
  EXPECT_NE(run(dir, base + " -o " + (dir / "out").string() + " --max-memory 0.01", &err), 0);
  EXPECT_NE(err.find("error: photo_2.exr, channel "), std::string::npos) << err;
  EXPECT_NE(err.find("passes the bound of 0.01 MB"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  EXPECT_EQ(run(dir, base + " -o " + (dir / "ok").string() + " --max-memory 1000", &err), 0) << err;
}

TEST(IntrinsicCollectionTool, AnIterationLimitWarnsAndStillWritesTheLayers) {
  TempDir dir;
  write_collection(dir);
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string() +
                           " --decompose photo_2.exr --no-previews --solver cg --cg-max-iterations 1";
  std::string err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "out").string(), &err), 0) << err;
  EXPECT_NE(err.find("warning: photo_2.exr, initialisation: conjugate gradients reached the iteration limit (1)"),
            std::string::npos) << err;
  const io::IntrinsicLayers layers = io::read_layers(dir / "out" / "photo_2.exr");
  for (const float v : layers.shading.values()) ASSERT_TRUE(std::isfinite(v));
  const nlohmann::json report = nlohmann::json::parse(read_text(dir / "out" / "report.json"));
  EXPECT_EQ(report["termination"]["type"], "no convergence");
  EXPECT_NE(report["termination"]["message"].get<std::string>().find("sweep 4"), std::string::npos);
}

TEST(IntrinsicCollectionTool, TransfersLighting) {
  TempDir dir;
  write_collection(dir);
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string();
  std::string err;
  ASSERT_EQ(run(dir, "transfer " + base + " --from photo_0.exr --to photo_2.exr -o " + (dir / "relit.exr").string(), &err),
            0)
      << err;
  const io::IntrinsicLayers layers = io::read_layers(dir / "relit.exr");
  EXPECT_EQ(layers.metadata.at("lighting_from"), "photo_0.exr");
  // The relit photo is albedo ⊙ transferred illumination.
  for (std::size_t i = 0; i < layers.input.size(); i += 97)
    EXPECT_NEAR(layers.input.data()[i], layers.albedo.data()[i] * std::max(0.0f, layers.shading.data()[i]),
                2e-3f * (1.0f + layers.input.data()[i]));
  // Several targets: each is harmonised to the source's lighting, one EXR per target in the folder.
  ASSERT_EQ(run(dir, "transfer " + base + " --from photo_0.exr --to photo_2.exr,photo_5.exr -o " +
                         (dir / "harmonised").string(), &err),
            0)
      << err;
  for (const std::string stem : {"photo_2", "photo_5"}) {
    const io::IntrinsicLayers relit = io::read_layers(dir / "harmonised" / (stem + ".exr"));
    EXPECT_EQ(relit.metadata.at("lighting_from"), "photo_0.exr") << stem;
    EXPECT_EQ(relit.input.width(), 48) << stem;
  }
}

TEST(IntrinsicCollectionTool, ChoosesTheGreyTarget) {
  TempDir dir;
  write_collection(dir);
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string() +
                           " --decompose photo_2.exr --no-previews";
  std::string err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "default").string(), &err), 0) << err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "luminance").string() + " --grey-target luminance", &err), 0) << err;
  const io::IntrinsicLayers single_image = io::read_layers(dir / "default" / "photo_2.exr");
  const io::IntrinsicLayers luminance = io::read_layers(dir / "luminance" / "photo_2.exr");
  EXPECT_EQ(single_image.metadata.at("grey_target"), "single-image");
  EXPECT_EQ(luminance.metadata.at("grey_target"), "luminance");
  EXPECT_EQ(single_image.metadata.at("pair_inlier_exponent"), "4");
  EXPECT_GT(intrinsic::test::max_abs_difference(single_image.shading, luminance.shading), 1e-3);
  EXPECT_NE(run(dir, base + " -o " + (dir / "bad").string() + " --grey-target median", &err), 0);
  EXPECT_NE(err.find("--grey-target"), std::string::npos) << err;
  EXPECT_NE(run(dir, base + " -o " + (dir / "bad").string() + " --pair-inlier-exponent -1", &err), 0);
  EXPECT_NE(err.find("--pair-inlier-exponent"), std::string::npos) << err;
}

TEST(IntrinsicCollectionTool, TakesAnotherMethodsShadingAsThePrior) {
  // photo_2's true illumination as the prior (a layers file), then the same times a ramp of e^0.6
  // from left to right (a plain RGB EXR): the ramp lands in the albedo where no pair reaches.
  TempDir dir;
  write_collection(dir);
  const auto rendered = test::render_collection({.photos = 6, .width = 48, .height = 36, .focal = 40.0f});
  const ImageF& truth = rendered.true_illumination[2];
  io::IntrinsicLayers prior;
  prior.input = rendered.photos[2].radiance;
  prior.albedo = rendered.true_albedo[2];
  prior.shading = truth;
  std::filesystem::create_directories(dir / "truth");
  io::write_layers(dir / "truth" / "photo_2.exr", prior);
  ImageF ramp = truth;
  for (int y = 0; y < ramp.height(); ++y)
    for (int x = 0; x < ramp.width(); ++x)
      for (int c = 0; c < 3; ++c) ramp(x, y, c) *= std::exp(0.6f * static_cast<float>(x) / static_cast<float>(ramp.width()));
  std::filesystem::create_directories(dir / "ramp");
  io::write_exr(dir / "ramp" / "photo_2.exr", ramp, {}, false);

  const std::string common =
      "--model " + (dir / "model").string() + " --images " + (dir / "images").string() + " --no-previews";
  const std::string base = common + " --decompose photo_2.exr";
  std::string err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "with_truth").string() + " --shading-prior " + (dir / "truth").string(), &err), 0)
      << err;
  ASSERT_EQ(run(dir, base + " -o " + (dir / "with_ramp").string() + " --shading-prior " + (dir / "ramp").string(), &err), 0)
      << err;
  const io::IntrinsicLayers with_truth = io::read_layers(dir / "with_truth" / "photo_2.exr");
  const io::IntrinsicLayers with_ramp = io::read_layers(dir / "with_ramp" / "photo_2.exr");
  EXPECT_EQ(with_truth.metadata.at("grey_target"), "shading-prior");
  EXPECT_EQ(with_truth.metadata.at("shading_prior"), (dir / "truth").string());
  // Mean log albedo ratio (truth prior / ramp prior) in the right quarter minus the left quarter:
  // 0.45 if all of the ramp went into the albedo, 0 if the prior were ignored. This collection's
  // points are dense (one every 0.25 m), so the pairs hold back part of it (0.26 measured).
  double left = 0.0, right = 0.0;
  int left_count = 0, right_count = 0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 48; ++x) {
      if (x >= 12 && x < 36) continue;
      const double d = std::log(with_truth.albedo(x, y, 1) / with_ramp.albedo(x, y, 1));
      (x < 12 ? left : right) += d;
      ++(x < 12 ? left_count : right_count);
    }
  EXPECT_GT(right / right_count - left / left_count, 0.15);

  EXPECT_NE(run(dir, base + " -o " + (dir / "bad").string() + " --shading-prior " + (dir / "ramp").string() +
                         " --grey-target luminance",
                &err),
            0);
  EXPECT_NE(err.find("--grey-target"), std::string::npos) << err;
  EXPECT_NE(run(dir, common + " -o " + (dir / "bad").string() + " --decompose photo_3.exr --shading-prior " +
                         (dir / "ramp").string(),
                &err),
            0);
  EXPECT_NE(err.find((dir / "ramp" / "photo_3.exr").string()), std::string::npos) << err;
  io::write_exr(dir / "ramp" / "photo_2.exr", ImageF(47, 36, 3, 1.0f), {}, false);
  EXPECT_NE(run(dir, base + " -o " + (dir / "bad").string() + " --shading-prior " + (dir / "ramp").string(), &err), 0);
  EXPECT_NE(err.find("47x36"), std::string::npos) << err;
  EXPECT_NE(err.find((dir / "ramp" / "photo_2.exr").string()), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

TEST(IntrinsicCollectionTool, ReportsMissingImagesAndUnknownPhotos) {
  TempDir dir;
  write_collection(dir);
  std::filesystem::remove(dir / "images" / "photo_3.exr");
  const std::string base = "--model " + (dir / "model").string() + " --images " + (dir / "images").string() + " -o " +
                           (dir / "out").string();
  std::string err;
  EXPECT_NE(run(dir, base, &err), 0);
  EXPECT_NE(err.find("error:"), std::string::npos);
  EXPECT_NE(err.find("photo_3.exr"), std::string::npos) << err;
  EXPECT_EQ(run(dir, base + " --skip-missing-images --decompose photo_0.exr", &err), 0) << err;
  EXPECT_NE(run(dir, base + " --skip-missing-images --decompose nope.exr", &err), 0);
  EXPECT_NE(err.find("nope.exr"), std::string::npos) << err;
}

}  // namespace
}  // namespace intrinsic::collection
