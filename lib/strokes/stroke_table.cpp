#include "intrinsic/strokes/stroke_table.hpp"

#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic::strokes {

std::uint8_t StrokeTable::add(const StrokeConstraint& constraint) {
  if (full())
    throw InvalidArgument("StrokeTable::add: the stroke table is full: it holds " + std::to_string(kMaxStrokes) +
                          " strokes, the most one-byte ids can name");
  constraints_.push_back(constraint);
  return static_cast<std::uint8_t>(constraints_.size());
}

const StrokeConstraint& StrokeTable::operator[](std::uint8_t id) const {
  if (id == 0 || id > constraints_.size())
    throw InvalidArgument("StrokeTable: no stroke of id " + std::to_string(id) + " (the table holds ids 1.." +
                          std::to_string(constraints_.size()) + ")");
  return constraints_[id - 1u];
}

}  // namespace intrinsic::strokes
