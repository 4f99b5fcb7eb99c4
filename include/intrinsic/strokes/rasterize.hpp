#pragma once

#include <optional>
#include <vector>

#include "intrinsic/core/image.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::strokes {

// Width of the band inside a scribble-mask region over which its weight fades in (pixels).
inline constexpr float kScribbleFadePx = 2.0f;

// The weight of pixel (x, y) in its region, the pixels whose `labels` equal labels(x, y): the
// squared fall-off of eq. 7 over the band kScribbleFadePx wide along the region's boundary,
// min(1, (d / kScribbleFadePx)^2), d being the distance from (x, y) to the nearest pixel outside
// the region (another label, or beyond the image border). A pixel next to the outside gets
// (1/2)^2 = 0.25, one touching it diagonally only (1.414/2)^2 = 0.5, any other 1. The one
// weighting of pixel regions: scribble masks (rasterize), strokes projected into a view
// (project_strokes) and flood-filled regions.
float region_weight(const ImageU8& labels, int x, int y);

// Rasterises strokes drawn on an image of width x height. A polyline stroke covers the pixels
// within radius_px of the polyline, with weight 1 - (d / radius_px)^2 at distance d; explicit
// pixels (scribble masks) have the region_weight of their region, the stroke's pixels. Strokes
// with a `frame` other than `frame` are skipped (all are kept when `frame` is absent). Points
// outside the image are clipped. Throws InvalidArgument for more than kMaxStrokes strokes.
StrokeMap rasterize(const std::vector<io::Stroke>& strokes, int width, int height,
                    std::optional<int> frame = std::nullopt);

}  // namespace intrinsic::strokes
