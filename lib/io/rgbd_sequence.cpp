#include "intrinsic/io/rgbd_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <utility>

#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "intrinsic/core/error.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"
#include "text_lines.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;
using detail::LineFields;
using detail::TextLines;

constexpr double kTumDepthScale = 5000.0;
constexpr double kMillimetreDepthScale = 1000.0;

// Not throwing: a listed name that cannot name a file (longer than NAME_MAX, say) names none.
bool is_file(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

// ---------------------------------------------------------------------------------------------
// Intrinsics

void check_intrinsics(const PinholeCamera& camera, const std::string& name) {
  require(camera.width >= 0 && camera.height >= 0 && (camera.width == 0) == (camera.height == 0),
          name + ".width and .height must both be positive, or both 0 (the first colour image's size)");
  require(std::isfinite(camera.fx) && camera.fx > 0.0f, name + ".fx must be a positive number");
  require(std::isfinite(camera.fy) && camera.fy > 0.0f, name + ".fy must be a positive number");
  require(std::isfinite(camera.cx), name + ".cx must be finite");
  require(std::isfinite(camera.cy), name + ".cy must be finite");
}

// The first file named `name` in `folder` or its parent.
std::optional<fs::path> find_beside(const fs::path& folder, const std::string& name) {
  for (const fs::path& dir : {folder, folder.parent_path()})
    if (is_file(dir / name)) return dir / name;
  return std::nullopt;
}

// camera-intrinsics.txt (7-Scenes): a 3x3 K, one row a line, no skew.
PinholeCamera read_intrinsics_matrix(const fs::path& path) {
  TextLines lines(path);
  Eigen::Matrix3d k;
  int rows = 0;
  std::string line;
  while (lines.next_data(line)) {
    if (rows == 3) lines.fail("more than 3 rows (expected a 3x3 camera matrix)");
    const LineFields fields(lines, line);
    fields.expect_count(3, "a row of the 3x3 camera matrix");
    for (int c = 0; c < 3; ++c) k(rows, c) = fields.real(c, "K(" + std::to_string(rows) + "," + std::to_string(c) + ")");
    ++rows;
  }
  if (rows != 3) throw ParseError(path.string(), "expected a 3x3 camera matrix, found " + std::to_string(rows) + " rows");
  if (k(0, 1) != 0.0 || k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0)
    throw ParseError(path.string(), "not a pinhole camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  PinholeCamera camera;
  camera.fx = static_cast<float>(k(0, 0));
  camera.fy = static_cast<float>(k(1, 1));
  camera.cx = static_cast<float>(k(0, 2));
  camera.cy = static_cast<float>(k(1, 2));
  try {
    check_intrinsics(camera, "K");
  } catch (const InvalidArgument& e) {
    throw ParseError(path.string(), e.what());
  }
  return camera;
}

struct Intrinsics {
  PinholeCamera camera;
  std::optional<double> depth_scale;  // from camera.json
};

Intrinsics find_intrinsics(const fs::path& folder, const RgbdSequenceOptions& options) {
  std::optional<CameraFile> file;
  if (!options.camera || !options.depth_scale)
    if (const auto json = find_beside(folder, "camera.json")) file = read_camera_json(*json);
  Intrinsics out;
  if (file) out.depth_scale = file->depth_scale;
  if (options.camera) {
    out.camera = *options.camera;
  } else if (file) {
    out.camera = file->camera;
  } else if (const auto matrix = find_beside(folder, "camera-intrinsics.txt")) {
    out.camera = read_intrinsics_matrix(*matrix);
  } else {
    throw IoError(folder.string() +
                  ": no intrinsics: neither camera.json nor camera-intrinsics.txt in the folder or its "
                  "parent, and no camera given");
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// TUM RGB-D

struct IndexEntry {
  double timestamp = 0.0;
  fs::path path;  // absolute: folder / listed name
  int line = 0;
};

[[noreturn]] void missing_listed_file(const TextLines& lines, int line, const fs::path& path) {
  throw IoError(lines.file() + ":" + std::to_string(line) + ": listed file " + path.string() + " does not exist");
}

// Two frames of one time stamp are ambiguous (which one does a pose or a depth map belong to?):
// a ParseError naming both lines.
class UniqueTimes {
 public:
  void add(const TextLines& lines, double timestamp, std::string_view text) {
    const auto [it, inserted] = first_line_.emplace(timestamp, lines.line_number());
    if (!inserted)
      lines.fail("time stamp " + std::string(text) + " is listed twice (line " + std::to_string(it->second) + " and " +
                 std::to_string(lines.line_number()) + ")");
  }

 private:
  std::map<double, int> first_line_;
};

// rgb.txt / depth.txt: "timestamp filename" lines; with `check_files`, each listed file must exist.
std::vector<IndexEntry> read_index(const fs::path& folder, const fs::path& path, bool check_files) {
  TextLines lines(path);
  std::vector<IndexEntry> entries;
  UniqueTimes times;
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_at_least(2, "timestamp filename");
    IndexEntry entry{fields.real(0, "timestamp"), folder / fs::path(std::string(fields.rest(1))), lines.line_number()};
    times.add(lines, entry.timestamp, fields[0]);
    if (check_files && !is_file(entry.path)) missing_listed_file(lines, entry.line, entry.path);
    entries.push_back(std::move(entry));
  }
  return entries;
}

RgbdFrameInfo make_frame(const IndexEntry& color, const IndexEntry& depth) {
  RgbdFrameInfo frame;
  frame.timestamp = color.timestamp;
  frame.name = color.path.stem().string();
  frame.color_path = color.path;
  frame.depth_path = depth.path;
  return frame;
}

// associations.txt: "ts_rgb rgb ts_depth depth" (TUM's associate.py). Some datasets (ICL-NUIM)
// list depth first; when rgb.txt names the second file of the first line but not the first,
// the columns are taken as swapped for the whole file.
std::vector<RgbdFrameInfo> read_associations(const fs::path& folder, const fs::path& path,
                                             const std::vector<IndexEntry>& colors) {
  std::set<fs::path> color_files;
  for (const IndexEntry& entry : colors) color_files.insert(entry.path);
  TextLines lines(path);
  std::vector<RgbdFrameInfo> frames;
  std::optional<bool> depth_first;
  UniqueTimes times;
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_count(4, "timestamp rgb_file timestamp depth_file");
    IndexEntry a{fields.real(0, "timestamp"), folder / fs::path(std::string(fields[1])), lines.line_number()};
    IndexEntry b{fields.real(2, "timestamp"), folder / fs::path(std::string(fields[3])), lines.line_number()};
    if (!depth_first) depth_first = !color_files.contains(a.path) && color_files.contains(b.path);
    if (*depth_first) std::swap(a, b);
    times.add(lines, a.timestamp, fields[*depth_first ? 2 : 0]);
    for (const IndexEntry* entry : {&a, &b})
      if (!is_file(entry->path)) missing_listed_file(lines, entry->line, entry->path);
    frames.push_back(make_frame(a, b));
  }
  return frames;
}

// Pairs each colour frame with a depth frame within `max_gap` seconds, one-to-one, closest
// pairs first (as TUM's associate.py does), in colour time order.
std::vector<RgbdFrameInfo> associate(std::vector<IndexEntry> colors, std::vector<IndexEntry> depths,
                                     double max_gap) {
  const auto by_time = [](const IndexEntry& a, const IndexEntry& b) { return a.timestamp < b.timestamp; };
  std::stable_sort(colors.begin(), colors.end(), by_time);
  std::stable_sort(depths.begin(), depths.end(), by_time);
  struct Candidate {
    double gap;
    std::size_t color, depth;
  };
  std::vector<Candidate> candidates;
  std::size_t first_depth = 0;
  for (std::size_t c = 0; c < colors.size(); ++c) {
    const double t = colors[c].timestamp;
    while (first_depth < depths.size() && depths[first_depth].timestamp < t - max_gap) ++first_depth;
    for (std::size_t d = first_depth; d < depths.size() && depths[d].timestamp <= t + max_gap; ++d)
      candidates.push_back({std::abs(depths[d].timestamp - t), c, d});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.gap < b.gap; });
  std::vector<std::optional<std::size_t>> depth_of(colors.size());
  std::vector<bool> depth_used(depths.size(), false);
  for (const Candidate& candidate : candidates) {
    if (depth_of[candidate.color] || depth_used[candidate.depth]) continue;
    depth_of[candidate.color] = candidate.depth;
    depth_used[candidate.depth] = true;
  }
  std::vector<RgbdFrameInfo> frames;
  for (std::size_t c = 0; c < colors.size(); ++c)
    if (depth_of[c]) frames.push_back(make_frame(colors[c], depths[*depth_of[c]]));
  return frames;
}

// The pose at time t from a time-sorted trajectory (see RgbdSequenceOptions::max_pose_gap).
std::optional<Rigid3d> pose_at(const std::vector<TumPose>& trajectory, double t, double max_gap) {
  if (trajectory.empty()) return std::nullopt;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                                      [](const TumPose& pose, double time) { return pose.timestamp < time; });
  if (after == trajectory.begin() || after == trajectory.end()) {
    const TumPose& nearest = after == trajectory.begin() ? trajectory.front() : trajectory.back();
    if (std::abs(nearest.timestamp - t) > max_gap) return std::nullopt;
    return to_rigid(nearest);
  }
  const TumPose& a = *(after - 1);
  const TumPose& b = *after;
  if (b.timestamp == t) return to_rigid(b);
  if (std::min(t - a.timestamp, b.timestamp - t) > max_gap) return std::nullopt;
  const double s = (t - a.timestamp) / (b.timestamp - a.timestamp);
  return interpolate(to_rigid(a), to_rigid(b), s);
}

std::vector<RgbdFrameInfo> tum_frames(const fs::path& folder, const RgbdSequenceOptions& options) {
  const fs::path associations = folder / "associations.txt";
  std::vector<RgbdFrameInfo> frames;
  if (is_file(associations)) {
    // rgb.txt only tells which column is the colour one; its files need not all exist.
    const std::vector<IndexEntry> colors = is_file(folder / "rgb.txt")
                                               ? read_index(folder, folder / "rgb.txt", /*check_files=*/false)
                                               : std::vector<IndexEntry>{};
    frames = read_associations(folder, associations, colors);
    // In time order, as frames paired from rgb.txt and depth.txt are: tracking follows the camera.
    std::stable_sort(frames.begin(), frames.end(),
                     [](const RgbdFrameInfo& a, const RgbdFrameInfo& b) { return a.timestamp < b.timestamp; });
  } else {
    for (const char* index : {"rgb.txt", "depth.txt"})
      if (!is_file(folder / index))
        throw IoError((folder / index).string() + ": missing (TUM layout without associations.txt)");
    std::vector<IndexEntry> colors = read_index(folder, folder / "rgb.txt", /*check_files=*/true);
    std::vector<IndexEntry> depths = read_index(folder, folder / "depth.txt", /*check_files=*/true);
    frames = associate(std::move(colors), std::move(depths), options.max_time_gap);
    if (frames.empty())
      throw IoError(folder.string() + ": no colour frame in rgb.txt has a depth frame in depth.txt within " +
                    std::to_string(options.max_time_gap) + " s");
  }
  const fs::path groundtruth = folder / "groundtruth.txt";
  if (is_file(groundtruth)) {
    std::vector<TumPose> trajectory = read_tum_trajectory(groundtruth);
    std::stable_sort(trajectory.begin(), trajectory.end(),
                     [](const TumPose& a, const TumPose& b) { return a.timestamp < b.timestamp; });
    for (RgbdFrameInfo& frame : frames) frame.world_from_camera = pose_at(trajectory, frame.timestamp, options.max_pose_gap);
  }
  return frames;
}

// ---------------------------------------------------------------------------------------------
// 7-Scenes

// frame-NNNNNN.pose.txt: a 4x4 camera-to-world matrix, row-major.
std::optional<Rigid3d> read_pose_matrix(const fs::path& path) {
  TextLines lines(path);
  Eigen::Matrix4d m;
  int rows = 0;
  bool finite = true;
  std::string line;
  while (lines.next_data(line)) {
    if (rows == 4) lines.fail("more than 4 rows (expected a 4x4 pose matrix)");
    const LineFields fields(lines, line);
    fields.expect_count(4, "a row of the 4x4 pose matrix");
    for (int c = 0; c < 4; ++c) {
      const auto value = detail::parse_real(fields[c]);
      if (!value) fields.fail("not a number: '" + std::string(fields[c]) + "'");
      finite = finite && std::isfinite(*value);
      m(rows, c) = *value;
    }
    ++rows;
  }
  if (rows != 4) throw ParseError(path.string(), "expected a 4x4 pose matrix, found " + std::to_string(rows) + " rows");
  if (!finite) return std::nullopt;
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  constexpr double kTolerance = 1e-3;
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > kTolerance ||
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > kTolerance || r.determinant() < 0.0)
    throw ParseError(path.string(), "not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)");
  // Snap to the nearest rotation: the file's values are rounded.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Rigid3d pose = Rigid3d::Identity();
  pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

std::optional<long> seven_scenes_number(const std::string& filename) {
  static const std::string prefix = "frame-";
  for (const char* suffix : {".color.png", ".color.jpg"}) {
    const std::string s(suffix);
    if (filename.size() > prefix.size() + s.size() && filename.starts_with(prefix) && filename.ends_with(s)) {
      const std::string digits = filename.substr(prefix.size(), filename.size() - prefix.size() - s.size());
      if (const auto number = detail::parse_integer<long>(digits); number && *number >= 0) return number;
    }
  }
  return std::nullopt;
}

bool has_seven_scenes_frames(const fs::path& folder) {
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && seven_scenes_number(entry.path().filename().string())) return true;
  return false;
}

std::vector<RgbdFrameInfo> seven_scenes_frames(const fs::path& folder) {
  std::map<long, fs::path> colors;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const std::string filename = entry.path().filename().string();
    if (const auto number = seven_scenes_number(filename)) {
      if (!colors.emplace(*number, entry.path()).second)
        throw IoError(entry.path().string() + ": a second colour image of frame " + std::to_string(*number));
    }
  }
  std::vector<RgbdFrameInfo> frames;
  for (const auto& [number, color] : colors) {
    RgbdFrameInfo frame;
    frame.timestamp = static_cast<double>(number);
    const std::string filename = color.filename().string();
    frame.name = filename.substr(0, filename.find(".color."));
    frame.color_path = color;
    frame.depth_path = folder / (frame.name + ".depth.png");
    if (!is_file(frame.depth_path)) throw IoError(frame.depth_path.string() + ": missing depth image of " + color.string());
    const fs::path pose = folder / (frame.name + ".pose.txt");
    if (is_file(pose)) frame.world_from_camera = read_pose_matrix(pose);
    frames.push_back(std::move(frame));
  }
  return frames;
}

// ---------------------------------------------------------------------------------------------
// Plain color/ + depth/ folders

std::map<std::string, fs::path> images_by_stem(const fs::path& folder) {
  std::map<std::string, fs::path> images;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || !is_image_file(entry.path())) continue;
    const std::string stem = entry.path().stem().string();
    const auto [it, inserted] = images.emplace(stem, entry.path());
    if (!inserted)
      throw IoError(folder.string() + ": two images with the stem '" + stem + "': " + it->second.filename().string() +
                    ", " + entry.path().filename().string());
  }
  return images;
}

std::vector<RgbdFrameInfo> folder_frames(const fs::path& folder) {
  const std::map<std::string, fs::path> colors = images_by_stem(folder / "color");
  const std::map<std::string, fs::path> depths = images_by_stem(folder / "depth");
  bool numeric = true;
  for (const auto& [stem, path] : colors) numeric = numeric && detail::parse_real(stem).has_value();
  std::vector<RgbdFrameInfo> frames;
  for (const auto& [stem, path] : colors) {
    const auto depth = depths.find(stem);
    if (depth == depths.end())
      throw IoError(path.string() + ": no depth image with the stem '" + stem + "' in " + (folder / "depth").string());
    RgbdFrameInfo frame;
    frame.timestamp = numeric ? *detail::parse_real(stem) : static_cast<double>(frames.size());
    frame.name = stem;
    frame.color_path = path;
    frame.depth_path = depth->second;
    frames.push_back(std::move(frame));
  }
  if (numeric)
    std::stable_sort(frames.begin(), frames.end(),
                     [](const RgbdFrameInfo& a, const RgbdFrameInfo& b) { return a.timestamp < b.timestamp; });
  return frames;
}

// ---------------------------------------------------------------------------------------------

std::optional<RgbdLayout> detect_layout(const fs::path& folder) {
  if (is_file(folder / "associations.txt") || (is_file(folder / "rgb.txt") && is_file(folder / "depth.txt")))
    return RgbdLayout::kTum;
  if (has_seven_scenes_frames(folder)) return RgbdLayout::kSevenScenes;
  if (fs::is_directory(folder / "color") && fs::is_directory(folder / "depth")) return RgbdLayout::kFolders;
  return std::nullopt;
}

void check_size(const fs::path& path, const PinholeCamera& camera, int width, int height) {
  if (width != camera.width || height != camera.height)
    throw IoError(path.string() + ": image is " + std::to_string(width) + "x" + std::to_string(height) +
                  ", the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
}

}  // namespace

std::string to_string(RgbdLayout layout) {
  switch (layout) {
    case RgbdLayout::kTum: return "tum";
    case RgbdLayout::kSevenScenes: return "7-scenes";
    case RgbdLayout::kFolders: return "folders";
  }
  return "unknown";
}

void RgbdSequenceOptions::validate() const {
  if (camera) check_intrinsics(*camera, "RgbdSequenceOptions.camera");
  require(!depth_scale || (std::isfinite(*depth_scale) && *depth_scale > 0.0),
          "RgbdSequenceOptions.depth_scale must be a positive number");
  require(std::isfinite(max_time_gap) && max_time_gap >= 0.0, "RgbdSequenceOptions.max_time_gap must be >= 0");
  require(std::isfinite(max_pose_gap) && max_pose_gap >= 0.0, "RgbdSequenceOptions.max_pose_gap must be >= 0");
}

RgbdSequence RgbdSequence::open(const fs::path& folder, const RgbdSequenceOptions& options) {
  options.validate();
  if (!fs::is_directory(folder)) throw IoError(folder.string() + ": not a folder");
  const auto layout = detect_layout(folder);
  if (!layout)
    throw IoError(folder.string() +
                  ": no RGB-D sequence found (expected rgb.txt + depth.txt or associations.txt (TUM), "
                  "frame-NNNNNN.color.png files (7-Scenes), or color/ + depth/ folders)");
  RgbdSequence sequence;
  sequence.layout_ = *layout;
  sequence.folder_ = folder;
  switch (*layout) {
    case RgbdLayout::kTum: sequence.frames_ = tum_frames(folder, options); break;
    case RgbdLayout::kSevenScenes: sequence.frames_ = seven_scenes_frames(folder); break;
    case RgbdLayout::kFolders: sequence.frames_ = folder_frames(folder); break;
  }
  if (sequence.frames_.empty()) throw IoError(folder.string() + ": the sequence has no frames");
  std::set<std::string> names;
  for (const RgbdFrameInfo& frame : sequence.frames_)
    if (!names.insert(frame.name).second)
      throw IoError(frame.color_path.string() + ": a second frame named '" + frame.name + "'");

  const Intrinsics intrinsics = find_intrinsics(folder, options);
  sequence.camera_ = intrinsics.camera;
  const RgbdFrameInfo& first = sequence.frames_.front();
  const ImageInfo color = read_image_info(first.color_path);
  if (sequence.camera_.width == 0) {
    sequence.camera_.width = color.width;
    sequence.camera_.height = color.height;
  }
  check_size(first.color_path, sequence.camera_, color.width, color.height);
  const ImageInfo depth = read_image_info(first.depth_path);
  check_size(first.depth_path, sequence.camera_, depth.width, depth.height);
  if (depth.channels != 1)
    throw IoError(first.depth_path.string() + ": a depth image must have one channel, found " +
                  std::to_string(depth.channels));

  sequence.depth_scale_ = options.depth_scale     ? *options.depth_scale
                          : intrinsics.depth_scale ? *intrinsics.depth_scale
                          : *layout == RgbdLayout::kTum ? kTumDepthScale
                                                         : kMillimetreDepthScale;
  return sequence;
}

bool RgbdSequence::has_ground_truth() const {
  return !frames_.empty() && std::all_of(frames_.begin(), frames_.end(), [](const RgbdFrameInfo& frame) {
    return frame.world_from_camera.has_value();
  });
}

RgbdFrame RgbdSequence::load(std::size_t index) const {
  require(index < frames_.size(), "RgbdSequence::load: frame index " + std::to_string(index) + " out of range (" +
                                      std::to_string(frames_.size()) + " frames)");
  const RgbdFrameInfo& info = frames_[index];
  ImageF color = read_image(info.color_path);
  check_size(info.color_path, camera_, color.width(), color.height());
  RgbdFrame frame;
  frame.non_finite_pixels = blacken_non_finite(color);
  frame.color = ImageF(color.width(), color.height(), 3);
  for (std::size_t i = 0; i < color.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c)
      frame.color.data()[i * 3 + c] = color.data()[i * color.channels() + (color.channels() >= 3 ? c : 0)];
  std::int64_t non_finite_depth = 0;
  frame.depth = load_depth(index, &non_finite_depth);
  frame.non_finite_pixels += non_finite_depth;
  return frame;
}

ImageF RgbdSequence::load_depth(std::size_t index, std::int64_t* non_finite) const {
  require(index < frames_.size(), "RgbdSequence::load_depth: frame index " + std::to_string(index) +
                                      " out of range (" + std::to_string(frames_.size()) + " frames)");
  const RgbdFrameInfo& info = frames_[index];
  ImageF depth = read_depth(info.depth_path, depth_scale_, non_finite);
  check_size(info.depth_path, camera_, depth.width(), depth.height());
  if (depth.channels() != 1)
    throw IoError(info.depth_path.string() + ": a depth image must have one channel, found " +
                  std::to_string(depth.channels()));
  return depth;
}

void RgbdSequence::restrict_to(std::size_t first, std::size_t last) {
  require(first <= last && last <= frames_.size(),
          "RgbdSequence::restrict_to: [" + std::to_string(first) + ", " + std::to_string(last) +
              ") is not a range of the " + std::to_string(frames_.size()) + " frames");
  frames_ = std::vector<RgbdFrameInfo>(frames_.begin() + static_cast<std::ptrdiff_t>(first),
                                       frames_.begin() + static_cast<std::ptrdiff_t>(last));
}

// ---------------------------------------------------------------------------------------------

std::vector<TumPose> read_tum_trajectory(const fs::path& path) {
  TextLines lines(path);
  std::vector<TumPose> poses;
  std::string line;
  while (lines.next_data(line)) {
    const LineFields fields(lines, line);
    fields.expect_count(8, "timestamp tx ty tz qx qy qz qw");
    TumPose pose;
    pose.timestamp = fields.real(0, "timestamp");
    pose.translation = {fields.real(1, "tx"), fields.real(2, "ty"), fields.real(3, "tz")};
    Eigen::Quaterniond q(fields.real(7, "qw"), fields.real(4, "qx"), fields.real(5, "qy"), fields.real(6, "qz"));
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 0.01) lines.fail("quaternion qx qy qz qw is not unit (norm " + detail::format_real(norm) + ")");
    pose.rotation = q.normalized();
    poses.push_back(pose);
  }
  return poses;
}

void write_tum_trajectory(const fs::path& path, const std::vector<TumPose>& poses) {
  std::string text = "# timestamp tx ty tz qx qy qz qw (camera-to-world)\n";
  for (const TumPose& pose : poses) {
    const Eigen::Quaterniond& q = pose.rotation;
    for (const double value : {pose.timestamp, pose.translation.x(), pose.translation.y(), pose.translation.z(),
                               q.x(), q.y(), q.z()}) {
      text += detail::format_real(value);
      text += ' ';
    }
    text += detail::format_real(q.w());
    text += '\n';
  }
  write_text_atomically(path, text);
}

// ---------------------------------------------------------------------------------------------

CameraFile read_camera_json(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const std::size_t end = std::min(text.size(), e.byte > 0 ? e.byte - 1 : 0);
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
    throw ParseError(path.string(), line, std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond double's range ("1e400") is an out_of_range, not a parse_error.
    throw ParseError(path.string(), std::string("invalid JSON: ") + e.what());
  }
  if (!json.is_object()) throw ParseError(path.string(), "expected a JSON object");
  const auto number = [&](const char* key) -> std::optional<double> {
    const auto it = json.find(key);
    if (it == json.end()) return std::nullopt;
    if (!it->is_number() || !std::isfinite(it->get<double>()))
      throw ParseError(path.string(), std::string("\"") + key + "\" must be a number");
    return it->get<double>();
  };
  const auto required = [&](const char* key) {
    const auto value = number(key);
    if (!value) throw ParseError(path.string(), std::string("missing \"") + key + "\"");
    return *value;
  };
  const auto size = [&](const char* key) {
    const auto value = number(key);
    if (value && (*value != std::floor(*value) || *value < 1.0 || *value > 1e6))
      throw ParseError(path.string(), std::string("\"") + key + "\" must be a positive integer");
    return value ? static_cast<int>(*value) : 0;
  };
  CameraFile out;
  out.camera.width = size("width");
  out.camera.height = size("height");
  out.camera.fx = static_cast<float>(required("fx"));
  out.camera.fy = static_cast<float>(required("fy"));
  out.camera.cx = static_cast<float>(required("cx"));
  out.camera.cy = static_cast<float>(required("cy"));
  out.depth_scale = number("depth_scale");
  try {
    check_intrinsics(out.camera, "camera");
    require(!out.depth_scale || *out.depth_scale > 0.0, "depth_scale must be a positive number");
  } catch (const InvalidArgument& e) {
    throw ParseError(path.string(), e.what());
  }
  return out;
}

void write_camera_json(const fs::path& path, const PinholeCamera& camera, std::optional<double> depth_scale) {
  camera.validate();
  require(!depth_scale || (std::isfinite(*depth_scale) && *depth_scale > 0.0),
          "write_camera_json: depth_scale must be a positive number");
  // A float's shortest decimal form, so that 0.1f is written as 0.1 and reads back as 0.1f.
  const auto decimal = [](float value) { return *detail::parse_real(detail::format_real(value)); };
  nlohmann::ordered_json json;
  json["width"] = camera.width;
  json["height"] = camera.height;
  json["fx"] = decimal(camera.fx);
  json["fy"] = decimal(camera.fy);
  json["cx"] = decimal(camera.cx);
  json["cy"] = decimal(camera.cy);
  if (depth_scale) json["depth_scale"] = *depth_scale;
  write_text_atomically(path, json.dump(2) + "\n");
}

}  // namespace intrinsic::io
