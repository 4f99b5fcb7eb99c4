#pragma once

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
  // Intrinsics; when absent, read from camera.json in the sequence folder or its parent
  // (or 7-Scenes' camera-intrinsics.txt); an error names what is missing.
  std::optional<PinholeCamera> camera;
  // Depth PNG units per metre; when absent: camera.json's "depth_scale", else 5000 for TUM,
  // 1000 for 7-Scenes and plain folders.
  std::optional<double> depth_scale;
  // TUM without associations.txt: the largest colour/depth timestamp gap accepted when pairing
  // each colour frame with its nearest depth frame (seconds).
  double max_time_gap = 0.02;
  // groundtruth.txt poses are interpolated to frame times; frames farther than this from the
  // nearest trajectory sample get no pose (seconds).
  double max_pose_gap = 0.05;

  void validate() const;
};

struct RgbdFrameInfo {
  double timestamp = 0.0;  // seconds; the frame index for layouts without time stamps
  std::string name;        // the colour file's stem, unique in the sequence
  std::filesystem::path color_path;
  std::filesystem::path depth_path;
  std::optional<Rigid3d> world_from_camera;  // ground truth, where the layout has it
};

struct RgbdFrame {
  ImageF color;  // linear RGB (sRGB-decoded), 3 channels
  ImageF depth;  // metres, 0 = invalid, 1 channel
};

// An RGB-D sequence on disk. The layout is detected from the folder's content.
class RgbdSequence {
 public:
  // Throws IoError / ParseError naming the file at fault.
  static RgbdSequence open(const std::filesystem::path& folder, const RgbdSequenceOptions& options = {});

  RgbdLayout layout() const { return layout_; }
  const std::filesystem::path& folder() const { return folder_; }
  const PinholeCamera& camera() const { return camera_; }
  double depth_scale() const { return depth_scale_; }
  const std::vector<RgbdFrameInfo>& frames() const { return frames_; }
  std::size_t size() const { return frames_.size(); }
  bool has_ground_truth() const;  // every frame has a pose

  // Reads frame `index`; colour and depth must have the camera's size (IoError otherwise).
  RgbdFrame load(std::size_t index) const;

  // Keeps frames [first, last) only.
  void restrict_to(std::size_t first, std::size_t last);

 private:
  RgbdLayout layout_ = RgbdLayout::kTum;
  std::filesystem::path folder_;
  PinholeCamera camera_;
  double depth_scale_ = 5000.0;
  std::vector<RgbdFrameInfo> frames_;
};

// A TUM trajectory file: "timestamp tx ty tz qx qy qz qw" lines, '#' comments.
std::vector<TumPose> read_tum_trajectory(const std::filesystem::path& path);
void write_tum_trajectory(const std::filesystem::path& path, const std::vector<TumPose>& poses);

// camera.json as this library reads and writes it: {"width", "height", "fx", "fy", "cx", "cy",
// optional "depth_scale"}; other keys are ignored.
struct CameraFile {
  PinholeCamera camera;
  std::optional<double> depth_scale;
};
CameraFile read_camera_json(const std::filesystem::path& path);
void write_camera_json(const std::filesystem::path& path, const PinholeCamera& camera,
                       std::optional<double> depth_scale = std::nullopt);

}  // namespace intrinsic::io
