#include "intrinsic/video/offline.hpp"

#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic::video {

SequenceResult decompose_sequence(IntrinsicVideo& video, std::size_t frames, const FrameLoader& load,
                                  const std::vector<io::Stroke>& strokes, const SequenceCallbacks& callbacks) {
  for (std::size_t k = 0; k < strokes.size(); ++k)
    require(strokes[k].frame && static_cast<std::size_t>(*strokes[k].frame) < frames,
            "decompose_sequence: strokes[" + std::to_string(k) + "] must name a frame in 0.." +
                std::to_string(frames) + " (exclusive)");
  SequenceResult out;
  out.poses.resize(frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const std::optional<RgbdInput> input = load(i);
    if (!input) continue;
    const FrameResult result = video.add_frame(input->rgb, input->depth, input->world_from_camera);
    out.poses[i] = result.world_from_camera;
    if (callbacks.frame_done) callbacks.frame_done(1, i, *input, result);
  }
  for (std::size_t k = 0; k < strokes.size(); ++k)
    require(out.poses[static_cast<std::size_t>(*strokes[k].frame)].has_value(),
            "decompose_sequence: strokes[" + std::to_string(k) + "] is drawn on frame " +
                std::to_string(*strokes[k].frame) + ", which could not be read");
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    out.strokes.push_back(video.add_stroke(strokes[k], *out.poses[static_cast<std::size_t>(*strokes[k].frame)]));
    if (callbacks.stroke_placed) callbacks.stroke_placed(k, out.strokes.back());
  }
  video.freeze_geometry();
  for (std::size_t i = 0; i < frames; ++i) {
    if (!out.poses[i]) continue;
    const std::optional<RgbdInput> input = load(i);
    if (!input) continue;
    const FrameResult result = video.add_frame(input->rgb, input->depth, *out.poses[i]);
    if (callbacks.frame_done) callbacks.frame_done(2, i, *input, result);
  }
  return out;
}

}  // namespace intrinsic::video
