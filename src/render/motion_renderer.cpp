#include "render/motion_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "core/file_util.h"
#include "render/gif_encoder.h"
#include "render/mp4_encoder.h"
#include "render/palette.h"
#include "stmc/error.h"

namespace stmc::render {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr int kPaletteSamples = 12;  // frames spread over the video for the GIF palette

}  // namespace

PictureFormat picture_format_from_path(const std::string& path) {
  const std::string ext = core::file_extension(path);
  if (ext == "png") return PictureFormat::kPng;
  if (ext == "gif") return PictureFormat::kGif;
  if (ext == "mp4") return PictureFormat::kMp4;
  throw_invalid(path + ": unknown picture format '" + (ext.empty() ? "" : "." + ext) +
                "' (expected .png for one frame, .gif or .mp4 for the animation)");
}

void check_render_output(const std::string& path, const RenderOptions& o) {
  const PictureFormat f = picture_format_from_path(path);
  const auto parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw_invalid(path + ": the folder " + parent.string() + " does not exist");
  check_picture_size(o.width, o.height);
  if (f == PictureFormat::kMp4 && (o.width % 2 || o.height % 2))
    throw_invalid("--size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                  ": MP4 (yuv420p) needs an even width and height");
  if (o.fps != 0 && (o.fps < 1 || o.fps > 120))
    throw_invalid("--fps " + std::to_string(o.fps) + " is out of range (1 to 120)");
  if (f == PictureFormat::kGif && o.fps > 50)
    throw_invalid("--fps " + std::to_string(o.fps) +
                  ": GIF frame delays are in centiseconds, use at most 50 fps");
  if (f != PictureFormat::kPng && o.frame >= 0)
    throw_invalid("--frame picks the frame of a .png picture; " + path +
                  " is an animation (drop --frame or write a .png)");
  if (o.frame < -1) throw_invalid("--frame must be 0 or more");
}

RenderStats render_to_file(const RenderScene& scene, const std::string& path,
                           const RenderOptions& o) {
  check_render_output(path, o);
  const PictureFormat format = picture_format_from_path(path);
  FramePainter painter(scene, o.width, o.height);
  RenderStats stats;
  std::string bytes;

  if (format == PictureFormat::kPng) {
    const int frame = o.frame < 0 ? painter.n_frames() / 2 : o.frame;
    if (frame >= painter.n_frames())
      throw_invalid("--frame " + std::to_string(frame) + " is past the motion's end (it has " +
                    std::to_string(painter.n_frames()) + " frames, 0 to " +
                    std::to_string(painter.n_frames() - 1) + ")");
    auto t0 = Clock::now();
    painter.paint(frame / painter.fps());
    stats.paint_s = seconds_since(t0);
    t0 = Clock::now();
    bytes = painter.png();
    stats.encode_s = seconds_since(t0);
    stats.frames = 1;
    stats.codec = "png";
  } else {
    // Output frames at the output rate over the motion's duration (its last frame included).
    const int fps = o.fps > 0 ? o.fps : std::max(1, static_cast<int>(std::lround(painter.fps())));
    const int n_out =
        std::max(1, static_cast<int>(std::floor(painter.duration_s() * fps + 1e-6)) + 1);
    auto time_of = [fps](int k) { return static_cast<double>(k) / fps; };
    if (format == PictureFormat::kGif) {
      auto t0 = Clock::now();
      std::vector<Picture> samples;
      const int n_samples = std::min(kPaletteSamples, n_out);
      for (int i = 0; i < n_samples; ++i) {
        painter.paint(time_of(n_samples > 1 ? i * (n_out - 1) / (n_samples - 1) : 0));
        samples.push_back(painter.picture());
      }
      GifEncoder gif(o.width, o.height, fps,
                     Palette::from_pictures(samples, GifEncoder::kMaxPaletteColours));
      samples.clear();
      stats.encode_s += seconds_since(t0);
      for (int k = 0; k < n_out; ++k) {
        t0 = Clock::now();
        painter.paint(time_of(k));
        const Picture pic = painter.picture();
        stats.paint_s += seconds_since(t0);
        t0 = Clock::now();
        gif.add_frame(pic);
        stats.encode_s += seconds_since(t0);
      }
      auto t1 = Clock::now();
      bytes = gif.finish();
      stats.encode_s += seconds_since(t1);
      stats.codec = "gif";
    } else {
      Mp4Encoder mp4(o.width, o.height, fps, o.threads);
      for (int k = 0; k < n_out; ++k) {
        auto t0 = Clock::now();
        painter.paint(time_of(k));
        const Picture pic = painter.picture();
        stats.paint_s += seconds_since(t0);
        t0 = Clock::now();
        mp4.add_frame(pic);
        stats.encode_s += seconds_since(t0);
      }
      auto t1 = Clock::now();
      bytes = mp4.finish();
      stats.encode_s += seconds_since(t1);
      stats.codec = mp4.codec_name();
    }
    stats.frames = n_out;
  }
  core::write_file_atomic(path, bytes);
  stats.bytes = bytes.size();
  return stats;
}

}  // namespace stmc::render
