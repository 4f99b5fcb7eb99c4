#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"

namespace intrinsic::io {

enum class RgbdLayout {
  kTum,          // rgb.txt + depth.txt [+ associations.txt] [+ groundtruth.txt]
  kSevenScenes,  // frame-NNNNNN.color.png, .depth.png, .pose.txt (4x4 camera-to-world)
  kFolders,      // color/ + depth/ with matching file stems
};

std::string to_string(RgbdLayout layout);

struct RgbdSequenceOptions {
  // Intrinsics; when given they override the files. When absent: camera.json in the sequence
  // folder or its parent, else (7-Scenes) camera-intrinsics.txt, a 3x3 K, in the folder or its
  // parent; an error names what is missing. A width and height of 0 (here or when the file has
  // none) take the size of the first colour image.
  std::optional<PinholeCamera> camera;
  // Depth PNG units per metre; when absent: camera.json's "depth_scale", else 5000 for TUM,
  // 1000 for 7-Scenes and plain folders.
  std::optional<double> depth_scale;
  // TUM without associations.txt: the largest colour/depth timestamp gap accepted when pairing
  // each colour frame with its nearest depth frame (seconds).
  double max_time_gap = 0.02;
  // groundtruth.txt poses are interpolated to frame times (core's interpolate between the two
  // samples around the frame; the nearest sample's pose just outside the trajectory's time
  // range); frames farther than this from the nearest trajectory sample get no pose (seconds).
  double max_pose_gap = 0.05;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

struct RgbdFrameInfo {
  // Seconds for TUM (the colour time stamp). Layouts without time stamps: the frame number
  // (7-Scenes' NNNNNN; a plain folder's stem when it is a number, else the frame's position).
  double timestamp = 0.0;
  std::string name;  // the colour file's stem (7-Scenes: "frame-NNNNNN"), unique in the sequence
  std::filesystem::path color_path;
  std::filesystem::path depth_path;
  // Ground truth where the layout has it: TUM's groundtruth.txt, 7-Scenes' pose files. A pose
  // file's rotation is snapped to the nearest rotation (real 7-Scenes files are orthonormal only
  // to ~1e-4; beyond 1e-3 the file is rejected); one holding non-finite values, as tracking
  // failures are marked, gives no pose.
  std::optional<Rigid3d> world_from_camera;
};

struct RgbdFrame {
  ImageF color;  // linear RGB (sRGB-decoded), 3 channels
  ImageF depth;  // metres, 0 = invalid, 1 channel
  // Pixels with a NaN or infinite value (the project's one policy): colour pixels read as
  // black (io::blacken_non_finite), depth values as invalid (0).
  std::int64_t non_finite_pixels = 0;
};

// An RGB-D sequence on disk. The layout is detected from the folder's content.
class RgbdSequence {
 public:
  // Throws IoError / ParseError naming the file (and line) at fault: no recognised layout,
  // missing index files, a listed file missing, malformed lines, a time stamp listed twice (in
  // rgb.txt, depth.txt or associations.txt's colour column), no frames, a first colour or
  // depth image whose size differs from the camera, a first depth image of more than one
  // channel. TUM frames are in time order, whatever the order of the index files' lines.
  static RgbdSequence open(const std::filesystem::path& folder, const RgbdSequenceOptions& options = {});

  RgbdLayout layout() const { return layout_; }
  const std::filesystem::path& folder() const { return folder_; }
  const PinholeCamera& camera() const { return camera_; }
  double depth_scale() const { return depth_scale_; }
  const std::vector<RgbdFrameInfo>& frames() const { return frames_; }
  std::size_t size() const { return frames_.size(); }
  bool has_ground_truth() const;  // every frame has a pose

  // Reads frame `index`; colour and depth must have the camera's size (IoError otherwise).
  // Grey colour files are repeated to three channels, alpha is dropped.
  RgbdFrame load(std::size_t index) const;
  // Only the depth of frame `index` (metres), checked as load() checks it; `non_finite`, when
  // given, is set to its NaN or infinite values (read as invalid).
  ImageF load_depth(std::size_t index, std::int64_t* non_finite = nullptr) const;

  // Keeps frames [first, last) only (InvalidArgument unless first <= last <= size()).
  void restrict_to(std::size_t first, std::size_t last);

 private:
  RgbdLayout layout_ = RgbdLayout::kTum;
  std::filesystem::path folder_;
  PinholeCamera camera_;
  double depth_scale_ = 5000.0;
  std::vector<RgbdFrameInfo> frames_;
};

// A TUM trajectory file: "timestamp tx ty tz qx qy qz qw" lines (camera-to-world), '#'
// comments and blank lines ignored. ParseError "file:line: ..." for a malformed line or a
// quaternion whose norm is not 1 (within 1%); quaternions are normalised.
std::vector<TumPose> read_tum_trajectory(const std::filesystem::path& path);
// Written atomically, numbers in their shortest exact decimal form (read back bit-identical).
void write_tum_trajectory(const std::filesystem::path& path, const std::vector<TumPose>& poses);

// camera.json as this library reads and writes it: {"width", "height", "fx", "fy", "cx", "cy",
// optional "depth_scale"} in this library's pixel convention; other keys are ignored. On reading,
// width and height may be absent (then 0: the size of the images it describes).
// read_camera_json throws ParseError naming the file (and line, for JSON syntax errors) for
// missing keys, wrong types or invalid values.
struct CameraFile {
  PinholeCamera camera;
  std::optional<double> depth_scale;
};
CameraFile read_camera_json(const std::filesystem::path& path);
void write_camera_json(const std::filesystem::path& path, const PinholeCamera& camera,
                       std::optional<double> depth_scale = std::nullopt);

}  // namespace intrinsic::io
