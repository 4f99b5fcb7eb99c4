#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "intrinsic/core/error.hpp"

namespace intrinsic {

// A dense image of `channels` interleaved values per pixel, row-major, top row first.
// Pixel (x, y) has its centre at integer coordinates; x grows right, y grows down.
template <typename T>
class Image {
 public:
  using value_type = T;

  Image() = default;
  Image(int width, int height, int channels, T fill = T{})
      : width_(width), height_(height), channels_(channels) {
    require(width >= 0 && height >= 0 && channels >= 1,
            "Image: width, height must be >= 0 and channels >= 1");
    data_.assign(static_cast<std::size_t>(width) * height * channels, fill);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width_) * height_; }
  std::size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }
  bool same_shape(const Image& other) const {
    return width_ == other.width_ && height_ == other.height_ && channels_ == other.channels_;
  }
  bool same_size(int width, int height) const { return width_ == width && height_ == height; }
  template <typename U>
  bool same_size(const Image<U>& other) const {
    return width_ == other.width() && height_ == other.height();
  }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  std::size_t index(int x, int y, int c = 0) const {
    return (static_cast<std::size_t>(y) * width_ + x) * channels_ + c;
  }
  T& operator()(int x, int y, int c = 0) { return data_[index(x, y, c)]; }
  const T& operator()(int x, int y, int c = 0) const { return data_[index(x, y, c)]; }
  T* pixel(int x, int y) { return data_.data() + index(x, y); }
  const T* pixel(int x, int y) const { return data_.data() + index(x, y); }
  T* row(int y) { return pixel(0, y); }
  const T* row(int y) const { return pixel(0, y); }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::span<T> values() { return data_; }
  std::span<const T> values() const { return data_; }

  void fill(T value) { std::fill(data_.begin(), data_.end(), value); }

  // Gives the image a new shape, keeping its storage when it is large enough; the values are
  // unspecified afterwards (for callers that overwrite every pixel).
  void reshape(int width, int height, int channels) {
    require(width >= 0 && height >= 0 && channels >= 1,
            "Image: width, height must be >= 0 and channels >= 1");
    width_ = width;
    height_ = height;
    channels_ = channels;
    data_.resize(static_cast<std::size_t>(width) * height * channels);
  }

 private:
  int width_ = 0;
  int height_ = 0;
  int channels_ = 0;
  std::vector<T> data_;
};

using ImageF = Image<float>;
using ImageU8 = Image<std::uint8_t>;
using ImageU16 = Image<std::uint16_t>;

// Channel `c` of `image` as a one-channel image.
template <typename T>
Image<T> extract_channel(const Image<T>& image, int c) {
  require(c >= 0 && c < image.channels(), "extract_channel: channel out of range");
  Image<T> out(image.width(), image.height(), 1);
  for (std::size_t i = 0; i < image.pixel_count(); ++i) out.data()[i] = image.data()[i * image.channels() + c];
  return out;
}

}  // namespace intrinsic
