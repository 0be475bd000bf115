// `stmc render`'s output step: a scene (render/frame_painter.h) to a PNG (one frame), an
// animated GIF or an MP4, chosen by the extension, written atomically. The options are checked
// by check_render_output() before any work (generation can take minutes).
#pragma once

#include <string>

#include "render/frame_painter.h"

namespace stmc::render {

enum class PictureFormat { kPng, kGif, kMp4 };

struct RenderOptions {
  int width = 640, height = 480;  // pixels
  int fps = 0;                    // output frame rate; 0: the motion's (rounded)
  int frame = -1;                 // PNG: the motion frame shown; -1: the middle one
  int threads = 1;                // MP4 encoder threads
};

// The format of `path` from its extension (.png .gif .mp4, any case). Error(kInvalidInput)
// naming the path and the accepted extensions.
PictureFormat picture_format_from_path(const std::string& path);

// Everything about the output that can be checked before the motion exists: the extension, the
// folder, the size (64 to 4096 px a side; even for MP4), fps (1 to 120; GIF at most 50, its
// delays are centiseconds), --frame only with PNG. Error(kInvalidInput).
void check_render_output(const std::string& path, const RenderOptions& options);

struct RenderStats {
  int frames = 0;       // pictures drawn into the output
  double paint_s = 0;   // drawing time, all frames
  double encode_s = 0;  // palette + encoding time
  size_t bytes = 0;     // file size
  std::string codec;    // "png", "gif", "h264" or "mpeg4"
};

// Draws and encodes the scene, then writes `path` atomically (nothing is left on failure).
// A frame index out of range is Error(kInvalidInput) naming the motion's frame count.
RenderStats render_to_file(const RenderScene& scene, const std::string& path,
                           const RenderOptions& options);

}  // namespace stmc::render
