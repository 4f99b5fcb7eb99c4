#pragma once

#include <optional>
#include <vector>

#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::strokes {

// Width of the band inside a scribble-mask region over which its weight fades in (pixels).
inline constexpr float kScribbleFadePx = 2.0f;

// Rasterises strokes drawn on an image of width x height. A polyline stroke covers the pixels
// within radius_px of the polyline, with weight 1 - (d / radius_px)^2 at distance d; explicit
// pixels (scribble masks) have weight (d_in / kScribbleFadePx)^2 capped at 1, d_in being the
// distance to the nearest pixel outside the region. Strokes with a `frame` other than
// `frame` are skipped (all are kept when `frame` is absent). Points outside the image are
// clipped. Throws InvalidArgument for more than kMaxStrokes strokes.
StrokeMap rasterize(const std::vector<io::Stroke>& strokes, int width, int height,
                    std::optional<int> frame = std::nullopt);

}  // namespace intrinsic::strokes
