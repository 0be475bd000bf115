// Draws one picture of `stmc render` with cairo: one or two skeleton panels side by side (each
// with its method's name), the floor grid, shadows and the pelvis path, and the timeline below
// with the playhead and the prompts playing highlighted (the paper's perceptual-study layout).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/timeline_layout.h"
#include "stmc/motion.h"
#include "stmc/timeline.h"

namespace stmc::render {

struct RenderPanel {
  std::string title;  // e.g. "STMC"; empty: no title row
  Motion motion;
};

struct RenderScene {
  std::vector<RenderPanel> panels;   // 1 or 2, left to right
  std::optional<Timeline> timeline;  // drawn under the panels; none: a plain time bar
};

// An 8-bit RGB picture, [height, width, 3] row-major.
struct Picture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  const uint8_t* pixel(int x, int y) const {
    return rgb.data() + (static_cast<size_t>(y) * width + x) * 3;
  }
};

// Colours (RGB 0-1) so tests can look for them.
struct Colour {
  double r, g, b;
};
inline constexpr Colour kBackground = {0.97, 0.97, 0.96};
inline constexpr Colour kLeftBone = {0.12, 0.42, 0.75};   // left side of the body: blue
inline constexpr Colour kRightBone = {0.85, 0.22, 0.16};  // right side: red
inline constexpr Colour kCentreBone = {0.30, 0.30, 0.32};
inline constexpr Colour kPlayhead = {0.90, 0.15, 0.10};

class FramePainter {
 public:
  // Validates the scene (1 or 2 panels, valid motions, same fps) and the size (each side 64 to
  // 4096 px), and fixes the cameras (one for all panels, framing every motion's extent).
  FramePainter(RenderScene scene, int width, int height);
  ~FramePainter();
  FramePainter(const FramePainter&) = delete;
  FramePainter& operator=(const FramePainter&) = delete;

  // Frames of the longest motion and its frame rate; the picture at time t shows each motion's
  // pose at t (linear between frames; a shorter motion holds its last pose).
  int n_frames() const { return n_frames_; }
  double fps() const { return fps_; }
  double duration_s() const { return (n_frames_ - 1) / fps_; }

  // Draws the picture at motion time `t_s` (0 = the first frame).
  void paint(double t_s);
  Picture picture() const;  // of the last paint()
  std::string png() const;  // of the last paint(), PNG bytes

  const Camera& camera(int panel) const { return cameras_[static_cast<size_t>(panel)]; }
  const std::vector<Rect>& panel_rects() const { return panel_rects_; }
  // The timeline's geometry; null when the scene has no timeline.
  const TimelineLayout* timeline_layout() const { return layout_ ? &*layout_ : nullptr; }
  // Pixel column of the playhead at motion time t_s.
  double playhead_x(double t_s) const;

  // Joint positions [24, 3] of panel p at motion time t_s (what paint() draws).
  std::vector<motion::Vec3> pose_at(int panel, double t_s) const;

 private:
  struct Cairo;
  void paint_panel(int panel, double t_s);
  void paint_timeline(double t_s);
  void paint_time_bar(double t_s);

  RenderScene scene_;
  int width_, height_;
  int n_frames_ = 0;
  double fps_ = 20;
  std::vector<Camera> cameras_;       // one per panel: the same view, the panel's own pixels
  motion::Vec3 box_lo_{}, box_hi_{};  // every joint of every motion, and the floor (m)
  std::vector<motion::Vec3> panel_lo_, panel_hi_;  // the same per panel
  std::vector<Rect> panel_rects_;
  double title_h_ = 0;
  std::optional<TimelineLayout> layout_;
  Rect time_bar_;
  std::unique_ptr<Cairo> cairo_;
};

// Checks a picture size before any work: each side 64 to 4096 pixels. Error(kInvalidInput).
void check_picture_size(int width, int height);

}  // namespace stmc::render
