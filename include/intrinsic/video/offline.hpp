#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/video/intrinsic_video.hpp"

namespace intrinsic::video {

// One recorded frame: linear RGB, depth (metres, 0 = invalid) and, when known, its pose.
struct RgbdInput {
  ImageF rgb;
  ImageF depth;
  std::optional<Rigid3f> world_from_camera;  // empty: tracked by ICP
};

// What decompose_sequence reports as it goes (each callback optional).
struct SequenceCallbacks {
  // After each frame of pass 1 (pass = 1) and pass 2 (pass = 2), with the frame's input.
  std::function<void(int pass, std::size_t frame, const RgbdInput& input, const FrameResult& result)> frame_done;
  // After stroke k was placed (and filled).
  std::function<void(std::size_t stroke, const StrokeResult& result)> stroke_placed;
};

struct SequenceResult {
  // Pass 1's pose of every frame; empty for a frame that `load` skipped in pass 1.
  std::vector<std::optional<Rigid3f>> poses;
  std::vector<StrokeResult> strokes;
};

// Reads frame i of the sequence; nullopt skips it (an unreadable or inconsistent frame: the
// loader reports why). Exceptions it throws end the run.
using FrameLoader = std::function<std::optional<RgbdInput>(std::size_t)>;

// The paper's two phases over a recorded sequence of `frames` frames, read by `load(i)` once per
// pass: pass 1 adds every frame (tracking, reconstruction, fusion); then every stroke is placed
// on the view of the frame it names (its `frame`, 0-based in this sequence) at pass 1's pose of
// that frame; then the geometry is frozen and pass 2 adds every frame again at pass 1's poses,
// now with the strokes and the complete model. A frame skipped in pass 1 is not read in pass 2;
// tracking resumes from the last pose. `video` should be fresh. Throws InvalidArgument for a
// stroke without a frame or with one outside [0, frames), before any frame is read, and for a
// stroke on a frame that pass 1 skipped, before any stroke is placed.
SequenceResult decompose_sequence(IntrinsicVideo& video, std::size_t frames, const FrameLoader& load,
                                  const std::vector<io::Stroke>& strokes = {},
                                  const SequenceCallbacks& callbacks = {});

}  // namespace intrinsic::video
