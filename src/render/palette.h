// A 256-colour palette for GIF output: median cut over a 5-bit-per-channel histogram of sample
// pictures (Heckbert 1982), and a nearest-colour lookup table. Our pictures are flat colours
// with antialiased edges, so 256 colours render them without visible banding; no dithering
// (dither noise would defeat GIF's LZW compression and the frame-difference rectangles).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "render/frame_painter.h"

namespace stmc::render {

class Palette {
 public:
  static constexpr int kMaxColours = 256;

  // From sample pictures (e.g. a dozen frames spread over the video): 1 to `max_colours`
  // (<= kMaxColours) colours.
  static Palette from_pictures(const std::vector<Picture>& samples, int max_colours = kMaxColours);

  int size() const { return static_cast<int>(colours_.size()); }
  const std::array<uint8_t, 3>& colour(int i) const { return colours_[static_cast<size_t>(i)]; }
  // Index of the palette colour nearest (squared RGB distance) to (r, g, b) at 5-bit precision.
  uint8_t index_of(uint8_t r, uint8_t g, uint8_t b) const {
    return lookup_[(static_cast<size_t>(r >> 3) << 10) | (static_cast<size_t>(g >> 3) << 5) |
                   (b >> 3)];
  }

 private:
  std::vector<std::array<uint8_t, 3>> colours_;
  std::vector<uint8_t> lookup_;  // [32 * 32 * 32]
};

}  // namespace stmc::render
