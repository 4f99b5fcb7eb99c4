// intrinsic-synth: renders the built-in synthetic scenes with exact ground truth, as an RGB-D
// sequence (TUM layout) or a photo collection (images + exact COLMAP model).
#include <cstdint>
#include <iostream>
#include <memory>
#include <regex>
#include <string>

#include "common/output_folder.hpp"
#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/writers.hpp"

namespace {

using namespace intrinsic;
namespace fs = std::filesystem;

struct Size {
  int width = 640;
  int height = 480;
};

Size parse_size(const std::string& text) {
  static const std::regex pattern(R"((\d{1,5})x(\d{1,5}))");
  std::smatch match;
  if (!std::regex_match(text, match, pattern))
    throw InvalidArgument("--size '" + text + "' is not WIDTHxHEIGHT, e.g. 640x480");
  const Size size{std::stoi(match[1]), std::stoi(match[2])};
  if (size.width < 8 || size.height < 8 || size.width > 8192 || size.height > 8192)
    throw InvalidArgument("--size '" + text + "': each side must lie in [8, 8192]");
  return size;
}

// Renders into a staged folder with a progress bar, then moves it into place.
template <typename Write>
int write_output(const fs::path& output, bool force, const std::string& label, int total, Write&& write) {
  tools::StagedFolder folder(output, force);
  std::unique_ptr<tools::Progress> progress;
  std::string brief;
  try {
    const synth::WriteSummary summary = write(folder.path(), [&](int done, int) {
      if (!progress) progress = std::make_unique<tools::Progress>(label, static_cast<std::size_t>(total));
      progress->advance();
      (void)done;
    });
    if (progress) progress->finish();
    folder.commit();
    brief = summary.brief();
  } catch (const std::exception& e) {
    // Name the file in the output folder asked for, not in the staging folder that goes with it.
    throw Error(folder.for_target(e.what()));
  }
  std::cout << output.string() << ": " << brief << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Renders the built-in synthetic scenes with exact ground truth (linear image = albedo x shading\n"
      "per pixel; depth, poses and cameras exact). Deterministic: the same seed gives the same files\n"
      "for any --threads.",
      "intrinsic-synth"};
  app.require_subcommand(1);
  tools::add_threads_option(app);
  app.fallthrough();
  app.footer(
      "Examples:\n"
      "  intrinsic-synth rgbd -o room --frames 60 --depth-noise\n"
      "  intrinsic-synth collection -o facade --views 25 --size 640x480");

  fs::path output;
  std::string size_text = "640x480";
  std::uint64_t seed = 0;
  bool force = false;
  auto add_common = [&](CLI::App* command) {
    command->add_option("-o,--output", output, "Output folder; must be empty or absent (see --force)")->required();
    command->add_option("--size", size_text, "Image size WIDTHxHEIGHT")->capture_default_str();
    command->add_option("--seed", seed, "Seed of the scene layout, textures, camera path and lighting")
        ->capture_default_str();
    command->add_flag("--force", force, "Replace a non-empty output folder");
  };

  int frames = 60;
  bool depth_noise = false, colored_lights = false;
  CLI::App* rgbd = app.add_subcommand("rgbd", "An RGB-D sequence of the room scene along a hand-held-like path");
  add_common(rgbd);
  rgbd->add_option("--frames", frames, "Number of frames (30 Hz)")->capture_default_str()->check(CLI::Range(1, 100000));
  rgbd->add_flag("--depth-noise", depth_noise, "Also write depth_noisy/ with a Kinect-like noise model");
  rgbd->add_flag("--colored-lights", colored_lights, "Warm and orange lights (RGB shading) instead of white (grey shading)");
  rgbd->footer(
      "Writes the TUM RGB-D layout: rgb/ (8-bit sRGB PNG), depth/ (16-bit PNG,\n"
      "z x 5000, 0 = none), depth_noisy/ (with --depth-noise), albedo/ and shading/ (linear RGB EXR),\n"
      "rgb.txt, depth.txt, associations.txt, groundtruth.txt (camera-to-world), camera.json and\n"
      "scene_info.json (objects, lights, colour-chart patches in world coordinates).");

  int views = 25, points_per_view = 400;
  CLI::App* collection =
      app.add_subcommand("collection", "A photo collection of the courtyard facade, each photo under its own sun and sky");
  add_common(collection);
  collection->add_option("--views", views, "Number of photos")->capture_default_str()->check(CLI::Range(2, 10000));
  collection->add_option("--points-per-view", points_per_view, "Surface points sampled per photo for the sparse model")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  collection->footer(
      "Writes images/ (8-bit sRGB PNG), depth/ (16-bit PNG, z in mm, 0 = sky), albedo/ and shading/\n"
      "(linear RGB EXR; shading is the RGB illumination), sparse/ (exact COLMAP text model: PINHOLE\n"
      "camera, exact poses, points with tracks of every photo that sees them), cameras.json (poses\n"
      "and per-photo lighting) and scene_info.json.");

  return tools::run_tool(app, argc, argv, [&] {
    const Size size = parse_size(size_text);
    if (rgbd->parsed()) {
      synth::RoomOptions room;
      room.seed = seed;
      room.colored_lights = colored_lights;
      const synth::Scene scene = synth::room_scene(room);
      const synth::Lighting lighting = synth::room_lighting(room);
      const PinholeCamera camera = synth::room_camera(size.width, size.height);
      const std::vector<Rigid3d> poses = synth::room_trajectory(frames, seed);
      synth::RgbdWriterOptions options;
      options.depth_noise = depth_noise;
      options.noise_seed = seed;
      return write_output(output, force, "rgbd", frames, [&](const fs::path& folder, const synth::WriteProgress& progress) {
        return synth::write_rgbd_sequence(folder, scene, lighting, camera, poses, options, progress);
      });
    }
    const synth::Scene scene = synth::facade_scene({seed});
    const PinholeCamera camera = synth::facade_camera(size.width, size.height);
    const std::vector<synth::CollectionView> list = synth::facade_views(views, seed);
    synth::CollectionWriterOptions options;
    options.tracks.points_per_view = points_per_view;
    options.tracks.seed = seed;
    return write_output(output, force, "collection", views, [&](const fs::path& folder, const synth::WriteProgress& progress) {
      return synth::write_photo_collection(folder, scene, camera, list, options, progress);
    });
  });
}
