#pragma once

#include "intrinsic/core/image.hpp"
#include "intrinsic/strokes/stroke_map.hpp"
#include "intrinsic/strokes/stroke_table.hpp"

namespace intrinsic::strokes {

// The strokes a view sees (section 5: re-projection into every frame): `view_ids` holds each
// pixel's stroke id as ray-cast from the model (0 = none). Each stroke's pixels form a region
// whose weight fades in over kScribbleFadePx from its boundary with the squared fall-off of
// eq. 7, as a scribble region's does: w = min(1, (d / kScribbleFadePx)^2), d being the distance
// to the nearest pixel outside the region (the image border counts as outside; region_weight in
// rasterize.hpp). Pixels where `keep` is given and <= 0.5 (foreground, no model) get no stroke
// and count as outside their stroke's region. The map's constraints are the whole table, so
// that its ids are the table's. Throws InvalidArgument for an id beyond the table, a `keep` of
// another size, or images with more than one channel.
StrokeMap project_strokes(const ImageU8& view_ids, const StrokeTable& table, const ImageF& keep = {});

}  // namespace intrinsic::strokes
