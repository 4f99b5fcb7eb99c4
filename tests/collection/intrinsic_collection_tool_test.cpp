// End-to-end runs of the intrinsic-collection tool on a collection the test writes.
#include <gtest/gtest.h>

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
