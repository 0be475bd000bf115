// MP4 video in memory with FFmpeg (libavcodec, libavformat, libswscale): H.264 through libx264
// when this FFmpeg build has it (Debian's does), else MPEG-4 part 2; yuv420p, so width and
// height must be even. The muxer writes through a seekable in-memory AVIOContext, and the
// caller writes the bytes atomically.
#pragma once

#include <memory>
#include <string>

#include "render/frame_painter.h"

namespace stmc::render {

class Mp4Encoder {
 public:
  // fps: a whole number of frames per second (1 to 120). threads: encoder threads (0: auto).
  Mp4Encoder(int width, int height, int fps, int threads = 1);
  ~Mp4Encoder();
  Mp4Encoder(const Mp4Encoder&) = delete;
  Mp4Encoder& operator=(const Mp4Encoder&) = delete;

  // "h264" or "mpeg4": the codec used.
  std::string codec_name() const;
  void add_frame(const Picture& picture);
  // Flushes the encoder, writes the trailer and returns the file's bytes.
  std::string finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stmc::render
