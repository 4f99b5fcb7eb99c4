#pragma once

#include <gtest/gtest.h>

#include <string>

#include "intrinsic/core/image.hpp"

namespace intrinsic::eval::test {

// An image whose value at (x, y, c) is f(x, y, c).
template <typename F>
ImageF image_from(int width, int height, int channels, F&& f) {
  ImageF image(width, height, channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) image(x, y, c) = static_cast<float>(f(x, y, c));
  return image;
}

// Runs `call`, expecting an exception of type E whose message contains every one of `parts`.
template <typename E, typename F>
void expect_error(F&& call, std::initializer_list<std::string> parts) {
  try {
    call();
    ADD_FAILURE() << "no exception thrown";
  } catch (const E& e) {
    for (const std::string& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "'" << e.what() << "' lacks '" << part << "'";
  }
}

}  // namespace intrinsic::eval::test
