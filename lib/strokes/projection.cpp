#include "intrinsic/strokes/projection.hpp"

#include <string>

#include "intrinsic/core/error.hpp"
#include "intrinsic/strokes/rasterize.hpp"

namespace intrinsic::strokes {

StrokeMap project_strokes(const ImageU8& view_ids, const StrokeTable& table, const ImageF& keep) {
  require(view_ids.channels() == 1, "project_strokes: view_ids must have 1 channel");
  require(keep.empty() || (keep.channels() == 1 && keep.same_size(view_ids)),
          "project_strokes: keep must be empty or a 1-channel image of view_ids' size");
  StrokeMap map(view_ids.width(), view_ids.height());
  map.constraints = table.constraints();
  for (std::size_t i = 0; i < view_ids.pixel_count(); ++i) {
    const std::uint8_t id = view_ids.data()[i];
    if (id > table.size())
      throw InvalidArgument("project_strokes: view_ids holds id " + std::to_string(id) + " beyond the table's " +
                            std::to_string(table.size()) + " strokes");
    if (id != 0 && (keep.empty() || keep.data()[i] > 0.5f)) map.id.data()[i] = id;
  }
  // The regions as kept: a dropped pixel is outside its stroke's region.
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x)
      if (map.id(x, y) != 0) map.weight(x, y) = region_weight(map.id, x, y);
  return map;
}

}  // namespace intrinsic::strokes
