#pragma once

// The body of the COLMAP model targets, text and binary: the input is an archive
// (fuzz_support.hpp) of the model's three files, laid out in a model folder (a file the archive
// lacks is absent), then read_colmap_model must return a consistent model or throw an Error.

#include <initializer_list>

#include "fuzz_support.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::fuzz {

inline int read_colmap_model_from(const std::uint8_t* data, std::size_t size,
                                  std::initializer_list<const char*> files) {
  static const fs::path folder = [] {
    const fs::path path = scratch_dir() / "sparse";
    fs::create_directories(path);
    return path;
  }();
  lay_out(folder, data, size, files);
  const auto model = parse([&] { return io::read_colmap_model(folder); });
  if (!model) return 0;
  expect_valid([&] { model->check_consistency("fuzz"); }, "ColmapModel::check_consistency");
  return 0;
}

}  // namespace intrinsic::fuzz
