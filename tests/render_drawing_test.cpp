// The drawing of `stmc render` (src/render): the camera frames the motion and a joint is drawn
// where it projects, the timeline strips sit at their times and tracks, the playhead moves with
// the frame, the prompts playing are highlighted, the GIF palette keeps flat colours exact.
#include <gtest/gtest.h>

#include <cmath>

#include "motion/synthetic_motion.h"
#include "render/frame_painter.h"
#include "render/palette.h"
#include "render/timeline_layout.h"
#include "stmc/error.h"

using namespace stmc;
using namespace stmc::render;

namespace {

// The README's example: walking on track 0 for 7 s, a wave on track 1 from 3 to 5 s.
Timeline walk_wave_timeline() {
  return parse_timelines(
      "walking forward # 0.0 # 7.0 # legs\nwave the right hand # 3.0 # 5.0 # right arm\n",
      "t.txt")[0];
}

double colour_distance(const uint8_t* px, const Colour& c) {
  return std::abs(px[0] - 255 * c.r) + std::abs(px[1] - 255 * c.g) + std::abs(px[2] - 255 * c.b);
}

bool is_background(const uint8_t* px) {
  return colour_distance(px, kBackground) < 6;
}

// The nearest pixel distance (in colour) to `c` within `radius` px of (x, y).
double best_match_near(const Picture& p, double x, double y, int radius, const Colour& c) {
  double best = 1e9;
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = static_cast<int>(std::lround(x)) + dx,
                py = static_cast<int>(std::lround(y)) + dy;
      if (px < 0 || py < 0 || px >= p.width || py >= p.height) continue;
      best = std::min(best, colour_distance(p.pixel(px, py), c));
    }
  return best;
}

}  // namespace

TEST(RenderCamera, FramesEveryJointOfTheMotionInsideThePanel) {
  const Motion m = motion::make_synthetic_motion("walk", 120);
  motion::Vec3 lo, hi;
  motion_extent(m.joints, m.n_frames, 0.4, &lo, &hi);
  const Rect panel = {10, 20, 300, 200};
  const Camera cam = Camera::frame_box(lo, hi, panel);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (size_t i = 0; i + 2 < m.joints.size(); i += 3) {
    double x, y;
    ASSERT_TRUE(cam.project({m.joints[i], m.joints[i + 1], m.joints[i + 2]}, &x, &y));
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  EXPECT_GE(x0, panel.x);
  EXPECT_LE(x1, panel.x + panel.w);
  EXPECT_GE(y0, panel.y);
  EXPECT_LE(y1, panel.y + panel.h);
  // Framed, not lost in the middle: the motion fills a good part of one of the panel's sides.
  EXPECT_GT(std::max((x1 - x0) / panel.w, (y1 - y0) / panel.h), 0.5);
  // Z is up on the screen: the head of frame 0 projects above its feet.
  double hx, hy, fx, fy;
  cam.project({m.joints[15 * 3], m.joints[15 * 3 + 1], m.joints[15 * 3 + 2]}, &hx, &hy);
  cam.project({m.joints[10 * 3], m.joints[10 * 3 + 1], m.joints[10 * 3 + 2]}, &fx, &fy);
  EXPECT_LT(hy, fy - 20);
}

TEST(RenderCamera, ProjectsTheBoxCentreToThePanelCentreAndKeepsHandedness) {
  const Rect panel = {0, 0, 400, 300};
  const Camera cam = Camera::frame_box({-1, -1, 0}, {1, 1, 2}, panel);
  double x, y;
  ASSERT_TRUE(cam.project({0, 0, 1}, &x, &y));
  EXPECT_NEAR(x, 200, 25);
  EXPECT_NEAR(y, 150, 25);
  // +Z goes up the screen.
  double ux, uy;
  cam.project({0, 0, 2}, &ux, &uy);
  EXPECT_LT(uy, y);
  // The figure's right (-X) is on the left of the picture for a camera in front of it.
  double rx, ry;
  cam.project({-1, 0, 1}, &rx, &ry);
  EXPECT_LT(rx, x);
}

TEST(RenderPainter, DrawsTheHeadAndTheBonesWhereTheyProject) {
  RenderScene scene;
  scene.panels.push_back({"", motion::make_synthetic_motion("wave", 40)});
  FramePainter painter(scene, 320, 240);
  painter.paint(0.0);
  const Picture pic = painter.picture();
  ASSERT_EQ(pic.width, 320);
  ASSERT_EQ(pic.rgb.size(), 320u * 240 * 3);
  const auto pose = painter.pose_at(0, 0.0);
  const Camera& cam = painter.camera(0);
  double hx, hy;
  ASSERT_TRUE(cam.project(pose[15], &hx, &hy));
  EXPECT_FALSE(is_background(pic.pixel(static_cast<int>(hx), static_cast<int>(hy))));
  // The left forearm (wrist 20 to elbow 18) faces the camera: blue at its middle; the right
  // upper arm (shoulder 17 to elbow 19) is red.
  auto mid = [&](int a, int b, double* x, double* y) {
    const motion::Vec3 m = {0.5 * (pose[a][0] + pose[b][0]), 0.5 * (pose[a][1] + pose[b][1]),
                            0.5 * (pose[a][2] + pose[b][2])};
    ASSERT_TRUE(cam.project(m, x, y));
  };
  double lx, ly, rx, ry;
  mid(20, 18, &lx, &ly);
  mid(19, 17, &rx, &ry);
  EXPECT_LT(best_match_near(pic, lx, ly, 1, kLeftBone), 40);
  EXPECT_LT(best_match_near(pic, rx, ry, 1, kRightBone), 40);
  EXPECT_GT(best_match_near(pic, lx, ly, 1, kRightBone), 150);
  // Far from the figure, above its head, only the background.
  EXPECT_TRUE(is_background(pic.pixel(static_cast<int>(hx), 2)));
}

TEST(RenderPainter, PoseAtInterpolatesAndHoldsTheLastFrame) {
  RenderScene scene;
  scene.panels.push_back({"a", motion::make_synthetic_motion("walk", 10)});
  scene.panels.push_back({"b", motion::make_synthetic_motion("walk", 20)});
  FramePainter painter(scene, 200, 100);
  EXPECT_EQ(painter.n_frames(), 20);
  const Motion& m = scene.panels[0].motion;
  const auto half = painter.pose_at(0, 2.5 / 20);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(half[4][k], 0.5 * (m.joints[(2 * 24 + 4) * 3 + k] + m.joints[(3 * 24 + 4) * 3 + k]),
                1e-12);
  const auto held = painter.pose_at(0, 15.0 / 20);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(held[4][k], m.joints[(9 * 24 + 4) * 3 + k]);
  // Two panels side by side, each half the width.
  ASSERT_EQ(painter.panel_rects().size(), 2u);
  EXPECT_DOUBLE_EQ(painter.panel_rects()[1].x, 100);
}

TEST(RenderTimeline, StripsSitAtTheirTimesAndTracks) {
  const Timeline tl = walk_wave_timeline();
  ASSERT_EQ(tl.n_tracks(), 2);
  const Rect area = {0, 300, 640, 100};
  const TimelineLayout lay(tl, area, 7.0);
  EXPECT_DOUBLE_EQ(lay.t0(), 0.0);
  EXPECT_DOUBLE_EQ(lay.t1(), 7.0);
  const Rect tr = lay.tracks_area();
  EXPECT_GE(tr.x, area.x);
  EXPECT_LE(tr.x + tr.w, area.x + area.w);
  EXPECT_GE(tr.y, area.y);
  EXPECT_LT(tr.y + tr.h, area.y + area.h);  // the axis below
  EXPECT_DOUBLE_EQ(lay.x_of_time(0), tr.x);
  EXPECT_DOUBLE_EQ(lay.x_of_time(7), tr.x + tr.w);
  EXPECT_DOUBLE_EQ(lay.x_of_time(3.5), tr.x + 0.5 * tr.w);
  ASSERT_EQ(lay.strips().size(), 2u);
  const Rect a = lay.strips()[0].rect, b = lay.strips()[1].rect;
  // Walk: the whole width on the first row; wave: 3 to 5 s on the second row, under it.
  EXPECT_NEAR(a.x, tr.x, 2);
  EXPECT_NEAR(a.x + a.w, tr.x + tr.w, 2);
  EXPECT_NEAR(b.x, tr.x + 3.0 / 7 * tr.w, 2);
  EXPECT_NEAR(b.w, 2.0 / 7 * tr.w, 3);
  EXPECT_GE(b.y, a.y + a.h);
  EXPECT_NEAR(a.h, b.h, 1e-9);
  EXPECT_NEAR(a.h, tr.h / 2, 3);
  EXPECT_TRUE(lay.active(0, 4.0) && lay.active(1, 4.0));
  EXPECT_TRUE(lay.active(0, 6.0) && !lay.active(1, 6.0));
  EXPECT_FALSE(lay.active(1, 5.0));  // [start, end)
}

TEST(RenderTimeline, ALongerMotionWidensTheRangeAndFramesMapFromTheEarliestStart) {
  Timeline tl = parse_timelines("walk # 2.0 # 4.0 # legs\n", "t.txt")[0];
  const TimelineLayout lay(tl, {0, 0, 400, 60}, 5.0);
  EXPECT_DOUBLE_EQ(lay.t0(), 2.0);
  EXPECT_DOUBLE_EQ(lay.t1(), 7.0);
  EXPECT_DOUBLE_EQ(lay.time_of_frame(20, 20), 3.0);
}

TEST(RenderTimeline, PlayheadMovesWithTheFrameAndActivePromptsAreHighlighted) {
  RenderScene scene;
  scene.panels.push_back({"", motion::make_synthetic_motion("walk", 141)});  // 7 s at 20 fps
  scene.timeline = walk_wave_timeline();
  FramePainter painter(scene, 480, 360);
  const TimelineLayout* lay = painter.timeline_layout();
  ASSERT_NE(lay, nullptr);
  const Rect tr = lay->tracks_area();
  // Frame 60 is 3 s: 3/7 of the way along the tracks.
  const double x60 = painter.playhead_x(60 / 20.0);
  EXPECT_NEAR(x60, tr.x + 3.0 / 7 * tr.w, 1e-9);
  EXPECT_LT(painter.playhead_x(20 / 20.0), x60);
  painter.paint(60 / 20.0);
  const Picture at3 = painter.picture();
  // The playhead's red on the first row at its column, not a few strips away.
  const double row_y = lay->track_rect(0).y + 0.8 * lay->track_rect(0).h;
  // (The 2 px line sits at a fractional column: look one pixel either side.)
  EXPECT_LT(best_match_near(at3, x60, row_y, 1, kPlayhead), 40);
  EXPECT_GT(best_match_near(at3, x60 - 60, row_y, 1, kPlayhead), 100);

  // The wave strip (interval 1): pale before 3 s, full colour while it plays (t = 4 s).
  const Rect w = lay->strips()[1].rect;
  const int sx = static_cast<int>(w.x + w.w - 6), sy = static_cast<int>(w.y + w.h - 4);
  painter.paint(20 / 20.0);
  const Picture at1 = painter.picture();
  painter.paint(80 / 20.0);
  const Picture at4 = painter.picture();
  auto lum = [](const uint8_t* p) { return p[0] + p[1] + p[2]; };
  EXPECT_LT(lum(at4.pixel(sx, sy)) + 120, lum(at1.pixel(sx, sy)));
  // The playhead moved with it.
  EXPECT_GT(best_match_near(at1, x60, row_y, 1, kPlayhead), 100);
}

TEST(RenderPainter, SideBySidePanelsShareOneScaleAndEachFramesItsOwnMotion) {
  // A walk (metres of path) and a wave (on the spot), in both orders.
  for (const bool walk_first : {true, false}) {
    RenderScene scene;
    scene.panels.push_back({"", motion::make_synthetic_motion(walk_first ? "walk" : "wave", 120)});
    scene.panels.push_back({"", motion::make_synthetic_motion(walk_first ? "wave" : "walk", 120)});
    FramePainter painter(scene, 480, 240);
    EXPECT_DOUBLE_EQ(painter.camera(0).focal_px(), painter.camera(1).focal_px());
    for (int p = 0; p < 2; ++p) {
      const Rect r = painter.panel_rects()[static_cast<size_t>(p)];
      const Motion& m = scene.panels[static_cast<size_t>(p)].motion;
      int outside = 0;
      for (size_t i = 0; i + 2 < m.joints.size(); i += 3) {
        double x, y;
        ASSERT_TRUE(
            painter.camera(p).project({m.joints[i], m.joints[i + 1], m.joints[i + 2]}, &x, &y));
        outside += !(x >= r.x && x <= r.x + r.w && y >= r.y && y <= r.y + r.h);
      }
      EXPECT_EQ(outside, 0) << "panel " << p << (walk_first ? " (walk first)" : " (wave first)");
    }
  }
}

TEST(RenderPainter, RejectsBadScenesAndSizes) {
  RenderScene none;
  EXPECT_THROW(FramePainter(none, 320, 240), Error);
  RenderScene one;
  one.panels.push_back({"", motion::make_synthetic_motion("walk", 5)});
  EXPECT_THROW(FramePainter(one, 32, 240), Error);
  EXPECT_THROW(FramePainter(one, 320, 5000), Error);
  RenderScene mixed = one;
  mixed.panels.push_back({"", motion::make_synthetic_motion("walk", 5, 30.0)});
  EXPECT_THROW(FramePainter(mixed, 320, 240), Error);
  RenderScene broken = one;
  broken.panels[0].motion.joints.pop_back();
  EXPECT_THROW(FramePainter(broken, 320, 240), Error);
}

TEST(RenderPalette, KeepsAFewFlatColoursExactly) {
  Picture p;
  p.width = 4;
  p.height = 1;
  p.rgb = {248, 248, 244, 248, 248, 244, 32, 104, 192, 216, 56, 40};
  const Palette pal = Palette::from_pictures({p});
  ASSERT_EQ(pal.size(), 3);
  for (int i = 0; i < 4; ++i) {
    const auto& c = pal.colour(pal.index_of(p.rgb[3 * i], p.rgb[3 * i + 1], p.rgb[3 * i + 2]));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], p.rgb[3 * i + k], 4);
  }
}

TEST(RenderPalette, CapsAtTwoHundredFiftySixColoursAndMapsToTheNearest) {
  Picture p;
  p.width = 64;
  p.height = 64;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int v : {x * 4, y * 4, (x + y) * 2}) p.rgb.push_back(static_cast<uint8_t>(v));
  const Palette pal = Palette::from_pictures({p});
  EXPECT_EQ(pal.size(), Palette::kMaxColours);
  double err = 0;
  for (size_t i = 0; i < p.rgb.size(); i += 3) {
    const auto& c = pal.colour(pal.index_of(p.rgb[i], p.rgb[i + 1], p.rgb[i + 2]));
    for (int k = 0; k < 3; ++k) err += std::abs(c[static_cast<size_t>(k)] - p.rgb[i + k]);
  }
  EXPECT_LT(err / p.rgb.size(), 12.0);  // a smooth 3-D gradient in 256 colours
}
