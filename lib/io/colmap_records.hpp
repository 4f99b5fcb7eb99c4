#pragma once

// Shared by the COLMAP text and binary readers: the consistency check and where each record
// was read, so that a consistency failure names the file and line (text) or record (binary).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <unordered_map>

#include "intrinsic/io/colmap.hpp"

namespace intrinsic::io::detail {

enum class ColmapRecordKind { kCamera = 0, kImage = 1, kPoint = 2 };

// The first inconsistency of a model: the record at fault and what is wrong with it.
struct ColmapProblem {
  ColmapRecordKind kind = ColmapRecordKind::kCamera;
  std::uint64_t id = 0;
  std::string what;  // starts with the record, e.g. "image 3: ..."
};
std::optional<ColmapProblem> find_colmap_problem(const ColmapModel& model);

// The files of one model and the position of each record in them: the line (text) or the
// 0-based record index (binary).
class ColmapSources {
 public:
  ColmapSources(const std::filesystem::path& folder, const std::string& extension);

  const std::filesystem::path& path(ColmapRecordKind kind) const { return paths_[index(kind)]; }
  void add(ColmapRecordKind kind, std::uint64_t id, std::size_t position) { positions_[index(kind)][id] = position; }
  // Throws ParseError "file:line: what" (text) or "file: record N: what" (binary).
  [[noreturn]] void fail(const ColmapProblem& problem) const;

 private:
  static std::size_t index(ColmapRecordKind kind) { return static_cast<std::size_t>(kind); }

  bool binary_;
  std::array<std::filesystem::path, 3> paths_;
  std::array<std::unordered_map<std::uint64_t, std::size_t>, 3> positions_;
};

// Parse the three files of `sources`, recording each record's position; syntax errors, wrong
// counts and duplicate ids throw here, consistency is left to find_colmap_problem.
ColmapModel read_colmap_text(ColmapSources& sources);
ColmapModel read_colmap_binary(ColmapSources& sources);

// A unit quaternion (qw qx qy qz, COLMAP's order) as a rotation; nullopt for a zero quaternion.
std::optional<Eigen::Matrix3d> rotation_from_colmap_quaternion(double qw, double qx, double qy, double qz);

}  // namespace intrinsic::io::detail
