// Animated GIF in memory with giflib: one global palette (render/palette.h) of at most 255
// colours plus one transparent index, looping forever (NETSCAPE2.0 block). Each frame after the
// first is stored as the rectangle that changed since the previous one, its unchanged pixels
// transparent (disposal "do not dispose"), so LZW codes long runs: a moving figure over a still
// floor costs little. Delays are centiseconds that add up to the frame times exactly
// (20 fps -> 5 cs each; 30 fps -> 3, 3, 4, ...).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/frame_painter.h"
#include "render/palette.h"

namespace stmc::render {

class GifEncoder {
 public:
  static constexpr int kMaxPaletteColours = 255;  // the 256th index is the transparent one

  // `palette`: at most kMaxPaletteColours colours.
  GifEncoder(int width, int height, double fps, Palette palette);
  ~GifEncoder();
  GifEncoder(const GifEncoder&) = delete;
  GifEncoder& operator=(const GifEncoder&) = delete;

  void add_frame(const Picture& picture);
  // Ends the file and returns its bytes; the encoder is then spent.
  std::string finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stmc::render
