#include "intrinsic/synth/writers.hpp"

#include <chrono>
#include <cstdio>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/synth/render.hpp"
#include "scene_info.hpp"

namespace intrinsic::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

void write_json(const fs::path& path, const json& value) { io::write_text_atomically(path, value.dump(1) + "\n"); }

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

// The ground-truth layers and depth of one rendered frame; returns the number of files written.
std::size_t write_frame_layers(const fs::path& folder, const std::string& stem, const RenderedFrame& frame,
                               double depth_scale, bool half_float) {
  io::write_depth_png(folder / "depth" / (stem + ".png"), frame.depth, depth_scale);
  io::write_exr(folder / "albedo" / (stem + ".exr"), frame.albedo, {}, half_float);
  io::write_exr(folder / "shading" / (stem + ".exr"), frame.shading, {}, half_float);
  return 3;
}

}  // namespace

std::string WriteSummary::brief() const {
  char text[160];
  if (points > 0)
    std::snprintf(text, sizeof(text), "%d views, %zu points, %zu observations, %zu files in %.1f s", frames, points,
                  observations, files, seconds);
  else
    std::snprintf(text, sizeof(text), "%d frames, %zu files in %.1f s", frames, files, seconds);
  return text;
}

std::string timestamp_name(double timestamp) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.6f", timestamp);
  return text;
}

void RgbdWriterOptions::validate() const {
  require(frame_rate > 0.0, "RgbdWriterOptions.frame_rate must be > 0");
  require(first_timestamp >= 0.0, "RgbdWriterOptions.first_timestamp must be >= 0");
  require(depth_scale > 0.0, "RgbdWriterOptions.depth_scale must be > 0");
  noise.validate();
}

void CollectionWriterOptions::validate() const {
  tracks.validate();
  require(depth_scale > 0.0, "CollectionWriterOptions.depth_scale must be > 0");
}

WriteSummary write_rgbd_sequence(const fs::path& folder, const Scene& scene, const Lighting& lighting,
                                 const PinholeCamera& camera, const std::vector<Rigid3d>& world_from_camera,
                                 const RgbdWriterOptions& options, const WriteProgress& progress) {
  options.validate();
  camera.validate();
  lighting.validate();
  const auto start = Clock::now();
  WriteSummary summary;
  const int frames = static_cast<int>(world_from_camera.size());
  std::ostringstream rgb_list, depth_list, associations;
  rgb_list << "# color images\n# file: synthetic room (intrinsic::synth)\n# timestamp filename\n";
  depth_list << "# depth maps\n# file: synthetic room (intrinsic::synth)\n# timestamp filename\n";
  std::vector<TumPose> trajectory;
  json timestamps = json::array(), poses = json::object();
  for (int k = 0; k < frames; ++k) {
    // The trajectory carries the time as the file names spell it, so that readers matching poses
    // to frames by time find them exactly.
    const std::string stem = timestamp_name(options.first_timestamp + k / options.frame_rate);
    const double timestamp = std::stod(stem);
    const Rigid3d& pose = world_from_camera[static_cast<std::size_t>(k)];
    const RenderedFrame frame = render(scene, lighting, camera, pose);
    io::write_png(folder / "rgb" / (stem + ".png"), frame.image);
    summary.files += 1 + write_frame_layers(folder, stem, frame, options.depth_scale, options.half_float);
    if (options.depth_noise) {
      const ImageF noisy = add_depth_noise(frame.depth, camera, options.noise, options.noise_seed, static_cast<std::uint64_t>(k));
      io::write_depth_png(folder / "depth_noisy" / (stem + ".png"), noisy, options.depth_scale);
      ++summary.files;
    }
    rgb_list << stem << " rgb/" << stem << ".png\n";
    depth_list << stem << " depth/" << stem << ".png\n";
    associations << stem << " rgb/" << stem << ".png " << stem << " depth/" << stem << ".png\n";
    trajectory.push_back(to_tum(timestamp, pose));
    timestamps.push_back(stem);
    poses[stem] = matrix_json(pose.matrix());
    ++summary.frames;
    if (progress) progress(k + 1, frames);
  }
  io::write_text_atomically(folder / "rgb.txt", rgb_list.str());
  io::write_text_atomically(folder / "depth.txt", depth_list.str());
  io::write_text_atomically(folder / "associations.txt", associations.str());
  io::write_tum_trajectory(folder / "groundtruth.txt", trajectory);
  io::write_camera_json(folder / "camera.json", camera, options.depth_scale);
  json info = detail::describe(scene);
  info["lighting"] = detail::describe(lighting);
  info["conventions"] = {
      {"world", "right-handed, z up, metres"},
      {"poses", "groundtruth.txt and poses_T_wc_4x4: camera-to-world; camera x right, y down, z forward"},
      {"depth_png", "uint16, z along the optical axis in metres times depth_scale, 0 = no surface"},
      {"layers", "albedo/*.exr and shading/*.exr are linear RGB; linear(rgb) = albedo * shading per pixel "
                 "(one ray per pixel centre, no anti-aliasing) up to 8-bit quantisation and clipping"}};
  info["depth_scale"] = options.depth_scale;
  info["frame_rate_hz"] = options.frame_rate;
  info["timestamps"] = timestamps;
  info["poses_T_wc_4x4"] = poses;
  if (options.depth_noise) {
    const DepthNoiseOptions& n = options.noise;
    info["kinect_noise_model"] = {{"sigma_a", n.sigma_a}, {"sigma_b", n.sigma_b}, {"sigma_z0", n.sigma_z0},
                                  {"baseline", n.baseline}, {"subpixel", n.subpixel}, {"z_min", n.z_min},
                                  {"z_max", n.z_max}, {"edge_rel", n.edge_relative}, {"edge_p", n.edge_drop_probability},
                                  {"dropout_p", n.dropout_probability}, {"blobs", {n.min_holes, n.max_holes}},
                                  {"blob_radius_px", {n.min_hole_radius, n.max_hole_radius}}, {"seed", options.noise_seed}};
  }
  write_json(folder / "scene_info.json", info);
  summary.files += 6;
  summary.seconds = seconds_since(start);
  return summary;
}

WriteSummary write_photo_collection(const fs::path& folder, const Scene& scene, const PinholeCamera& camera,
                                    const std::vector<CollectionView>& views, const CollectionWriterOptions& options,
                                    const WriteProgress& progress) {
  options.validate();
  camera.validate();
  const auto start = Clock::now();
  WriteSummary summary;
  const int count = static_cast<int>(views.size());
  json view_list = json::array();
  for (int k = 0; k < count; ++k) {
    const CollectionView& view = views[static_cast<std::size_t>(k)];
    const RenderedFrame frame = render(scene, view.lighting, camera, view.world_from_camera);
    io::write_png(folder / "images" / (view.name + ".png"), frame.image);
    summary.files += 1 + write_frame_layers(folder, view.name, frame, options.depth_scale, options.half_float);

    const Rigid3d camera_from_world = view.world_from_camera.inverse();
    const Eigen::Quaterniond q(camera_from_world.rotation());
    json lighting = {{"kind", view.lighting_kind}, {"sun_el", view.sun_elevation_deg}, {"sun_az", view.sun_azimuth_deg}};
    if (!view.lighting.directional_lights.empty()) {
      const DirectionalLight& sun = view.lighting.directional_lights.front();
      lighting["sun_direction_world"] = detail::to_json(sun.direction);
      lighting["sun_col"] = detail::to_json(sun.color);
      lighting["sun_str"] = sun.irradiance;
      lighting["sun_angle"] = sun.angular_radius * 2.0 * 180.0 / std::numbers::pi;
    }
    lighting["zenith"] = detail::to_json(view.lighting.sky.zenith);
    lighting["horizon"] = detail::to_json(view.lighting.sky.horizon);
    lighting["sky_str"] = view.lighting.sky.strength;
    lighting["model"] = detail::describe(view.lighting);
    view_list.push_back({{"name", view.name},
                         {"image", "images/" + view.name + ".png"},
                         {"T_wc", matrix_json(view.world_from_camera.matrix())},
                         {"R_cw", matrix_json(camera_from_world.rotation())},
                         {"t_cw", detail::to_json(Eigen::Vector3d(camera_from_world.translation()))},
                         {"q_cw_wxyz", {q.w(), q.x(), q.y(), q.z()}},
                         {"center_world", detail::to_json(Eigen::Vector3d(view.world_from_camera.translation()))},
                         {"lighting", lighting}});
    if (progress) progress(k + 1, count);
  }
  const io::ColmapModel model = make_colmap_model(scene, camera, views, options.tracks);
  io::write_colmap_text(folder / "sparse", model);
  summary.files += 3;
  summary.points = model.points.size();
  for (const auto& [id, point] : model.points) summary.observations += point.track.size();

  json cameras = {{"width", camera.width},
                  {"height", camera.height},
                  {"fx", camera.fx},
                  {"fy", camera.fy},
                  {"cx", camera.cx},
                  {"cy", camera.cy},
                  {"depth_scale", options.depth_scale},
                  {"pixel_convention", "pixel (u, v) centre at integer coordinates (COLMAP files: +0.5)"},
                  {"pose_convention", "T_wc camera-to-world, camera axes x right, y down, z forward; R_cw, t_cw map "
                                      "world to camera (x_c = R_cw x_w + t_cw); world right-handed, z up, metres"},
                  {"sun_convention", "sun_el elevation deg; sun_az deg from the facade normal (-y) towards +x; "
                                     "sun_str = irradiance on a surface facing the sun (shading units); sun_angle = "
                                     "angular diameter deg; sky radiance strength * (horizon + (zenith - horizon) * "
                                     "dir_z)"},
                  {"views", view_list}};
  write_json(folder / "cameras.json", cameras);
  write_json(folder / "scene_info.json", detail::describe(scene));
  summary.files += 2;
  summary.frames = count;
  summary.seconds = seconds_since(start);
  return summary;
}

}  // namespace intrinsic::synth
