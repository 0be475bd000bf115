#include "render/frame_painter.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::render {

// Vec3 is a std::array, so its operators (motion/rotation.h) are not found by ADL.
using motion::operator+;
using motion::operator-;
using motion::operator*;

namespace {

constexpr const char* kFont = "DejaVu Sans";
constexpr double kGridStepM = 0.5;
constexpr double kBoneRadiusM = 0.025;  // half the drawn bone thickness
constexpr double kHeadRadiusM = 0.09;
constexpr double kFloorPadM = 1.5;  // the grid around the motion's extent (clipped to the panel)

// Strip colours, one per interval in file order (a qualitative palette).
constexpr Colour kStripColours[] = {{0.27, 0.51, 0.71}, {0.89, 0.47, 0.13}, {0.30, 0.63, 0.31},
                                    {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.84, 0.38, 0.64},
                                    {0.50, 0.50, 0.50}, {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}};

void set_colour(cairo_t* cr, const Colour& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

Colour mix(const Colour& a, const Colour& b, double t) {
  return {a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b)};
}

// Which colour a bone (joint j to its parent) gets: by the side of the body of joint j.
const Colour& bone_colour(int j) {
  const std::string_view name = motion::kSmplJointNames[static_cast<size_t>(j)];
  if (name.rfind("left_", 0) == 0) return kLeftBone;
  if (name.rfind("right_", 0) == 0) return kRightBone;
  return kCentreBone;
}

// Text clipped to `width` px, with "..." when it does not fit.
std::string fit_text(cairo_t* cr, const std::string& text, double width) {
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  if (ext.x_advance <= width) return text;
  std::string s = text;
  while (!s.empty()) {
    s.pop_back();
    // Do not cut a UTF-8 sequence in half.
    while (!s.empty() && (static_cast<unsigned char>(s.back()) & 0xC0) == 0x80) s.pop_back();
    if (!s.empty()) s.pop_back();
    const std::string t = s + "...";
    cairo_text_extents(cr, t.c_str(), &ext);
    if (ext.x_advance <= width) return t;
  }
  return "";
}

void rounded_rect(cairo_t* cr, const Rect& r, double radius) {
  const double rad = std::min({radius, 0.5 * r.w, 0.5 * r.h});
  cairo_new_sub_path(cr);
  cairo_arc(cr, r.x + r.w - rad, r.y + rad, rad, -M_PI / 2, 0);
  cairo_arc(cr, r.x + r.w - rad, r.y + r.h - rad, rad, 0, M_PI / 2);
  cairo_arc(cr, r.x + rad, r.y + r.h - rad, rad, M_PI / 2, M_PI);
  cairo_arc(cr, r.x + rad, r.y + rad, rad, M_PI, 3 * M_PI / 2);
  cairo_close_path(cr);
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

std::string format_seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", t);
  return buf;
}

}  // namespace

struct FramePainter::Cairo {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  ~Cairo() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
};

void check_picture_size(int width, int height) {
  if (width < 64 || height < 64 || width > 4096 || height > 4096)
    throw_invalid("picture size " + std::to_string(width) + "x" + std::to_string(height) +
                  " is out of range: each side must be 64 to 4096 pixels (e.g. --size 640x480)");
}

FramePainter::FramePainter(RenderScene scene, int width, int height)
    : scene_(std::move(scene)), width_(width), height_(height) {
  check_picture_size(width, height);
  if (scene_.panels.empty() || scene_.panels.size() > 2)
    throw_invalid("render: one or two motions side by side, not " +
                  std::to_string(scene_.panels.size()));
  fps_ = scene_.panels[0].motion.fps;
  for (const auto& p : scene_.panels) {
    p.motion.validate();
    if (std::abs(p.motion.fps - fps_) > 1e-9)
      throw_invalid("render: the motions side by side have different frame rates (" +
                    std::to_string(fps_) + " and " + std::to_string(p.motion.fps) + " fps)");
    n_frames_ = std::max(n_frames_, p.motion.n_frames);
  }
  if (scene_.timeline && scene_.timeline->intervals.empty()) scene_.timeline.reset();

  // Vertical split: titles, the skeleton panels, the timeline (or a thin time bar).
  const bool titled = std::any_of(scene_.panels.begin(), scene_.panels.end(),
                                  [](const RenderPanel& p) { return !p.title.empty(); });
  title_h_ = titled ? std::clamp(0.06 * height_, 14.0, 40.0) : 0.0;
  double bottom_h = 0;
  if (scene_.timeline) {
    const int tracks = std::max(1, scene_.timeline->n_tracks());
    bottom_h = std::clamp(tracks * 0.085 * height_ + 18.0, 0.18 * height_, 0.42 * height_);
  } else {
    bottom_h = std::clamp(0.05 * height_, 10.0, 24.0);
  }
  const double panel_y = title_h_, panel_h = height_ - title_h_ - bottom_h;
  const double panel_w = static_cast<double>(width_) / scene_.panels.size();
  // Each panel frames its own motion (every joint of every frame, its shadow, a head's margin
  // above the head), all panels at one zoom and eye distance so that sizes and speeds compare.
  std::vector<std::vector<motion::Vec3>> framed(scene_.panels.size());
  std::vector<motion::Vec3> lo(scene_.panels.size()), hi(scene_.panels.size());
  for (size_t i = 0; i < scene_.panels.size(); ++i) {
    const Motion& m = scene_.panels[i].motion;
    motion_extent(m.joints, m.n_frames, 0.0, &lo[i], &hi[i]);
    motion_extent(m.joints, m.n_frames, 0.0, &box_lo_, &box_hi_, i > 0);
    for (size_t k = 0; k + 2 < m.joints.size(); k += 3) {
      const double* j = &m.joints[k];
      framed[i].push_back({j[0], j[1], j[2]});
      framed[i].push_back({j[0], j[1], 0.0});
      if ((k / 3) % kNumJoints == 15) framed[i].push_back({j[0], j[1], j[2] + kHeadRadiusM});
    }
  }
  panel_lo_ = lo;
  panel_hi_ = hi;
  CameraOptions view;
  view.distance_m = Camera::auto_distance(box_lo_, box_hi_);
  for (size_t i = 0; i < scene_.panels.size(); ++i) {
    panel_rects_.push_back({i * panel_w, panel_y, panel_w, panel_h});
    CameraOptions fitted = view;
    fitted.focal_px = 0;
    const double f =
        Camera::frame_points(framed[i], lo[i], hi[i], panel_rects_[i], fitted).focal_px();
    view.focal_px = i == 0 ? f : std::min(view.focal_px, f);
  }
  for (size_t i = 0; i < scene_.panels.size(); ++i)
    cameras_.push_back(Camera::frame_points(framed[i], lo[i], hi[i], panel_rects_[i], view));
  const Rect bottom = {0, height_ - bottom_h, static_cast<double>(width_), bottom_h};
  if (scene_.timeline) {
    layout_.emplace(*scene_.timeline, bottom, duration_s());
  } else {
    time_bar_ = {8, bottom.y + 0.3 * bottom_h, width_ - 16.0, 0.4 * bottom_h};
  }

  cairo_ = std::make_unique<Cairo>();
  cairo_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_, height_);
  if (cairo_surface_status(cairo_->surface) != CAIRO_STATUS_SUCCESS)
    throw_internal("render: cairo could not make a " + std::to_string(width_) + "x" +
                   std::to_string(height_) + " surface");
  cairo_->cr = cairo_create(cairo_->surface);
}

FramePainter::~FramePainter() = default;

std::vector<motion::Vec3> FramePainter::pose_at(int panel, double t_s) const {
  const Motion& m = scene_.panels[static_cast<size_t>(panel)].motion;
  const double f = std::clamp(t_s * fps_, 0.0, static_cast<double>(m.n_frames - 1));
  const int f0 = static_cast<int>(std::floor(f));
  const int f1 = std::min(f0 + 1, m.n_frames - 1);
  const double u = f - f0;
  std::vector<motion::Vec3> out(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) {
      const double a = m.joints[(static_cast<size_t>(f0) * kNumJoints + j) * 3 + k];
      const double b = m.joints[(static_cast<size_t>(f1) * kNumJoints + j) * 3 + k];
      out[static_cast<size_t>(j)][static_cast<size_t>(k)] = a + u * (b - a);
    }
  return out;
}

double FramePainter::playhead_x(double t_s) const {
  if (layout_) return layout_->x_of_time(layout_->time_of_frame(t_s * fps_, fps_));
  const double u = duration_s() > 0 ? std::clamp(t_s / duration_s(), 0.0, 1.0) : 0.0;
  return time_bar_.x + u * time_bar_.w;
}

void FramePainter::paint(double t_s) {
  cairo_t* cr = cairo_->cr;
  cairo_reset_clip(cr);
  set_colour(cr, kBackground);
  cairo_paint(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  for (size_t p = 0; p < scene_.panels.size(); ++p) paint_panel(static_cast<int>(p), t_s);
  // The time shown, in the timeline's seconds, in the corner of the first panel.
  const Rect& r0 = panel_rects_[0];
  const double t_shown = layout_ ? layout_->time_of_frame(t_s * fps_, fps_) : t_s;
  cairo_set_font_size(cr, std::clamp(0.035 * height_, 9.0, 16.0));
  cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
  cairo_move_to(cr, r0.x + 8, r0.y + r0.h - 6);
  cairo_show_text(cr, format_seconds(t_shown).c_str());
  if (layout_)
    paint_timeline(t_s);
  else
    paint_time_bar(t_s);
  cairo_surface_flush(cairo_->surface);
}

void FramePainter::paint_panel(int panel, double t_s) {
  cairo_t* cr = cairo_->cr;
  const Rect& r = panel_rects_[static_cast<size_t>(panel)];
  const Camera& cam = cameras_[static_cast<size_t>(panel)];
  const motion::Vec3& lo = panel_lo_[static_cast<size_t>(panel)];
  const motion::Vec3& hi = panel_hi_[static_cast<size_t>(panel)];
  cairo_save(cr);
  cairo_rectangle(cr, r.x, 0, r.w, r.y + r.h);
  cairo_clip(cr);
  auto line = [&](const motion::Vec3& a, const motion::Vec3& b) {
    double ax, ay, bx, by;
    if (!cam.project(a, &ax, &ay) || !cam.project(b, &bx, &by)) return;
    cairo_move_to(cr, ax, ay);
    cairo_line_to(cr, bx, by);
  };

  // Floor grid on z = 0 around the motion, at multiples of kGridStepM (clipped to the panel).
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.83, 0.83, 0.81);
  const double gx0 = std::floor((lo[0] - kFloorPadM) / kGridStepM) * kGridStepM;
  const double gx1 = std::ceil((hi[0] + kFloorPadM) / kGridStepM) * kGridStepM;
  const double gy0 = std::floor((lo[1] - kFloorPadM) / kGridStepM) * kGridStepM;
  const double gy1 = std::ceil((hi[1] + kFloorPadM) / kGridStepM) * kGridStepM;
  for (double x = gx0; x <= gx1 + 1e-9; x += kGridStepM) line({x, gy0, 0}, {x, gy1, 0});
  for (double y = gy0; y <= gy1 + 1e-9; y += kGridStepM) line({gx0, y, 0}, {gx1, y, 0});
  cairo_stroke(cr);

  const Motion& m = scene_.panels[static_cast<size_t>(panel)].motion;
  // The pelvis path on the floor, the whole motion.
  cairo_set_source_rgba(cr, 0, 0, 0, 0.13);
  cairo_set_line_width(cr, 1.5);
  for (int f = 0; f + 1 < m.n_frames; ++f) {
    const double* a = &m.joints[static_cast<size_t>(f) * kNumJoints * 3];
    const double* b = &m.joints[static_cast<size_t>(f + 1) * kNumJoints * 3];
    line({a[0], a[1], 0}, {b[0], b[1], 0});
  }
  cairo_stroke(cr);

  const std::vector<motion::Vec3> pose = pose_at(panel, t_s);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  // Shadow: the bones dropped onto the floor.
  cairo_set_source_rgba(cr, 0, 0, 0, 0.16);
  for (int j = 1; j < kNumJoints; ++j) {
    const auto& a = pose[static_cast<size_t>(j)];
    const auto& b = pose[static_cast<size_t>(motion::kSmplParents[static_cast<size_t>(j)])];
    const double depth = cam.to_camera({a[0], a[1], 0})[2];
    cairo_set_line_width(cr, std::clamp(2 * kBoneRadiusM * cam.pixels_per_metre(depth), 1.5, 14.0));
    line({a[0], a[1], 0}, {b[0], b[1], 0});
    cairo_stroke(cr);
  }

  // Bones, far ones first so that the near side is drawn over them.
  std::vector<std::pair<double, int>> order;
  for (int j = 1; j < kNumJoints; ++j) {
    const auto& a = pose[static_cast<size_t>(j)];
    const auto& b = pose[static_cast<size_t>(motion::kSmplParents[static_cast<size_t>(j)])];
    order.push_back({cam.to_camera(0.5 * (a + b))[2], j});
  }
  order.push_back({cam.to_camera(pose[15])[2], -15});  // the head
  std::sort(order.begin(), order.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  for (const auto& [depth, j] : order) {
    const double ppm = cam.pixels_per_metre(depth);
    if (j < 0) {
      double hx, hy;
      if (!cam.project(pose[15], &hx, &hy)) continue;
      cairo_arc(cr, hx, hy, std::max(3.0, kHeadRadiusM * ppm), 0, 2 * M_PI);
      set_colour(cr, mix(kCentreBone, {1, 1, 1}, 0.35));
      cairo_fill_preserve(cr);
      set_colour(cr, kCentreBone);
      cairo_set_line_width(cr, 1.5);
      cairo_stroke(cr);
      continue;
    }
    set_colour(cr, bone_colour(j));
    cairo_set_line_width(cr, std::clamp(2 * kBoneRadiusM * ppm, 1.5, 14.0));
    line(pose[static_cast<size_t>(j)],
         pose[static_cast<size_t>(motion::kSmplParents[static_cast<size_t>(j)])]);
    cairo_stroke(cr);
  }
  cairo_restore(cr);

  const std::string& title = scene_.panels[static_cast<size_t>(panel)].title;
  if (!title.empty()) {
    cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 0.6 * title_h_);
    const std::string t = fit_text(cr, title, r.w - 8);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    cairo_move_to(cr, r.x + 0.5 * (r.w - ext.x_advance), 0.75 * title_h_);
    cairo_show_text(cr, t.c_str());
    cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  if (panel > 0) {  // a divider between the methods
    cairo_set_source_rgb(cr, 0.75, 0.75, 0.73);
    cairo_set_line_width(cr, 1.0);
    cairo_move_to(cr, std::round(r.x) + 0.5, 4);
    cairo_line_to(cr, std::round(r.x) + 0.5, r.y + r.h - 4);
    cairo_stroke(cr);
  }
}

void FramePainter::paint_timeline(double t_s) {
  cairo_t* cr = cairo_->cr;
  const TimelineLayout& lay = *layout_;
  const Timeline& tl = *scene_.timeline;
  const double t_now = lay.time_of_frame(t_s * fps_, fps_);

  // Track rows.
  for (int k = 0; k < lay.n_tracks(); ++k) {
    const Rect row = lay.track_rect(k);
    cairo_rectangle(cr, row.x, row.y, row.w, row.h);
    cairo_set_source_rgb(cr, k % 2 ? 0.93 : 0.95, k % 2 ? 0.93 : 0.95, k % 2 ? 0.92 : 0.94);
    cairo_fill(cr);
  }
  // Strips: pale when idle, full colour with a dark border while they play.
  const double row_h = lay.track_rect(0).h;
  const double font = std::clamp(0.32 * row_h, 8.0, 15.0);
  for (const StripBox& s : lay.strips()) {
    const auto& iv = tl.intervals[static_cast<size_t>(s.interval)];
    const Colour base = kStripColours[static_cast<size_t>(s.interval) %
                                      (sizeof kStripColours / sizeof kStripColours[0])];
    const bool on = lay.active(s.interval, t_now);
    rounded_rect(cr, s.rect, 4);
    set_colour(cr, on ? base : mix(base, {1, 1, 1}, 0.62));
    cairo_fill_preserve(cr);
    set_colour(cr, on ? mix(base, {0, 0, 0}, 0.45) : mix(base, {1, 1, 1}, 0.3));
    cairo_set_line_width(cr, on ? 2.0 : 1.0);
    cairo_stroke(cr);

    cairo_save(cr);
    cairo_rectangle(cr, s.rect.x + 1, s.rect.y + 1, s.rect.w - 2, s.rect.h - 2);
    cairo_clip(cr);
    const bool two_lines = s.rect.h >= 2.6 * font;
    const double text_y = two_lines ? s.rect.y + 0.5 * s.rect.h - 0.15 * font
                                    : s.rect.y + 0.5 * s.rect.h + 0.35 * font;
    cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                           on ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, font);
    if (on)
      cairo_set_source_rgb(cr, 1, 1, 1);
    else
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, s.rect.x + 5, text_y);
    cairo_show_text(cr, fit_text(cr, iv.text, s.rect.w - 8).c_str());
    if (two_lines) {
      std::string parts;
      for (const auto& n : body_part_names(iv.bodyparts)) parts += (parts.empty() ? "" : ", ") + n;
      cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_ITALIC, CAIRO_FONT_WEIGHT_NORMAL);
      cairo_set_font_size(cr, 0.85 * font);
      cairo_move_to(cr, s.rect.x + 5, text_y + 1.2 * font);
      cairo_show_text(cr, fit_text(cr, parts, s.rect.w - 8).c_str());
    }
    cairo_restore(cr);
  }

  // Time axis: a tick every 1, 2 or 5 s, labelled in seconds.
  const Rect& ax = lay.axis_area();
  const double span = lay.t1() - lay.t0();
  const double step = span <= 12 ? 1 : span <= 30 ? 2 : span <= 80 ? 5 : 10;
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, std::clamp(0.6 * ax.h, 7.0, 11.0));
  cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
  cairo_set_line_width(cr, 1.0);
  for (double t = std::ceil(lay.t0() / step) * step; t <= lay.t1() + 1e-9; t += step) {
    const double x = std::round(lay.x_of_time(t)) + 0.5;
    cairo_move_to(cr, x, ax.y);
    cairo_line_to(cr, x, ax.y + 0.3 * ax.h);
    cairo_stroke(cr);
    char label[32];
    std::snprintf(label, sizeof label, "%g", t);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, label, &ext);
    const double lx = std::clamp(x - 0.5 * ext.x_advance, ax.x, ax.x + ax.w - ext.x_advance);
    cairo_move_to(cr, lx, ax.y + 0.92 * ax.h);
    cairo_show_text(cr, label);
  }

  // Playhead over the tracks, with the time beside it.
  const double px = playhead_x(t_s);
  const Rect& tr = lay.tracks_area();
  set_colour(cr, kPlayhead);
  cairo_set_line_width(cr, 2.0);
  cairo_move_to(cr, px, tr.y);
  cairo_line_to(cr, px, tr.y + tr.h);
  cairo_stroke(cr);
  cairo_move_to(cr, px - 5, tr.y);
  cairo_line_to(cr, px + 5, tr.y);
  cairo_line_to(cr, px, tr.y + 6);
  cairo_close_path(cr);
  cairo_fill(cr);
}

void FramePainter::paint_time_bar(double t_s) {
  cairo_t* cr = cairo_->cr;
  const Rect& b = time_bar_;
  rounded_rect(cr, b, 0.5 * b.h);
  cairo_set_source_rgb(cr, 0.87, 0.87, 0.86);
  cairo_fill(cr);
  const double px = playhead_x(t_s);
  rounded_rect(cr, {b.x, b.y, std::max(b.h, px - b.x), b.h}, 0.5 * b.h);
  set_colour(cr, kPlayhead);
  cairo_fill(cr);
}

Picture FramePainter::picture() const {
  Picture p;
  p.width = width_;
  p.height = height_;
  p.rgb.resize(static_cast<size_t>(width_) * height_ * 3);
  const unsigned char* data = cairo_image_surface_get_data(cairo_->surface);
  const int stride = cairo_image_surface_get_stride(cairo_->surface);
  for (int y = 0; y < height_; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    uint8_t* out = p.rgb.data() + static_cast<size_t>(y) * width_ * 3;
    for (int x = 0; x < width_; ++x) {
      const uint32_t v = row[x];  // CAIRO_FORMAT_RGB24: 0x00RRGGBB in a native-endian word
      out[3 * x] = static_cast<uint8_t>(v >> 16);
      out[3 * x + 1] = static_cast<uint8_t>(v >> 8);
      out[3 * x + 2] = static_cast<uint8_t>(v);
    }
  }
  return p;
}

std::string FramePainter::png() const {
  std::string bytes;
  const cairo_status_t st =
      cairo_surface_write_to_png_stream(cairo_->surface, append_to_string, &bytes);
  if (st != CAIRO_STATUS_SUCCESS)
    throw_internal(std::string("render: cairo PNG encoding failed: ") + cairo_status_to_string(st));
  return bytes;
}

}  // namespace stmc::render
