#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::strokes {

// The strokes placed in a scene model: id -> what the stroke asks (Meka et al. 2017, section 5).
// A volume's per-voxel stroke id k > 0 points at entry k; 0 is "no stroke". Ids are one byte, as
// in the paper, so a table holds at most kMaxStrokes strokes; ids are given in order 1, 2, ...
// and never reused, so that a voxel's id keeps its meaning for the life of the model.
class StrokeTable {
 public:
  // Adds a stroke and returns its id (1..kMaxStrokes). Throws InvalidArgument ("the stroke table
  // is full: ...") when it already holds kMaxStrokes strokes; the table is then unchanged.
  std::uint8_t add(const StrokeConstraint& constraint);

  std::size_t size() const { return constraints_.size(); }
  bool empty() const { return constraints_.empty(); }
  bool full() const { return constraints_.size() == kMaxStrokes; }
  // The stroke of id `id` (1..size()); throws InvalidArgument for any other id.
  const StrokeConstraint& operator[](std::uint8_t id) const;
  // All strokes, entry k - 1 for id k (the layout of StrokeMap::constraints).
  const std::vector<StrokeConstraint>& constraints() const { return constraints_; }

 private:
  std::vector<StrokeConstraint> constraints_;
};

}  // namespace intrinsic::strokes
