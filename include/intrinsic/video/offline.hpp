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
  std::vector<Rigid3f> poses;  // pass 1's pose of every frame
  std::vector<StrokeResult> strokes;
};

// The paper's two phases over a recorded sequence of `frames` frames, read by `load(i)` once per
// pass: pass 1 adds every frame (tracking, reconstruction, fusion); then every stroke is placed
// on the view of the frame it names (its `frame`, 0-based in this sequence) at pass 1's pose of
// that frame; then the geometry is frozen and pass 2 adds every frame again at pass 1's poses,
// now with the strokes and the complete model. `video` should be fresh. Throws InvalidArgument
// for a stroke without a frame or with one outside [0, frames), before any frame is read.
SequenceResult decompose_sequence(IntrinsicVideo& video, std::size_t frames,
                                  const std::function<RgbdInput(std::size_t)>& load,
                                  const std::vector<io::Stroke>& strokes = {},
                                  const SequenceCallbacks& callbacks = {});

}  // namespace intrinsic::video
