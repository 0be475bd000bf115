// `stmc render`'s files (src/render/motion_renderer.h): a PNG, a GIF and an MP4 of a synthetic
// motion written and read back with the real decoders (cairo, giflib, libavformat), bad
// options rejected before anything is written, the CLI's exit statuses, and the BVH reader that
// lets `stmc render` take our own .bvh files.
#include <cairo.h>
#include <gif_lib.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <cmath>
#include <filesystem>

#include "motion/rotation.h"
#include "motion/synthetic_motion.h"
#include "render/motion_renderer.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "test_support.h"

using namespace stmc;
using namespace stmc::render;
namespace fs = std::filesystem;

namespace {

RenderScene walk_scene(int n_frames) {
  RenderScene s;
  s.panels.push_back({"STMC", motion::make_synthetic_motion("walk", n_frames)});
  s.panels.push_back({"SINC", motion::make_synthetic_motion("wave", n_frames)});
  s.timeline = parse_timelines(
      "walking forward # 0.0 # 2.0 # legs\nwave the right hand # 0.5 # 1.5 # right arm\n",
      "t.txt")[0];
  return s;
}

}  // namespace

TEST(RenderOutput, PngIsTheChosenFramePixelForPixel) {
  const std::string d = test::temp_dir("render_png");
  const RenderScene scene = walk_scene(30);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.frame = 12;
  const RenderStats st = render_to_file(scene, d + "/f.png", o);
  EXPECT_EQ(st.frames, 1);
  EXPECT_EQ(st.codec, "png");
  cairo_surface_t* s = cairo_image_surface_create_from_png((d + "/f.png").c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  ASSERT_EQ(cairo_image_surface_get_width(s), 320);
  ASSERT_EQ(cairo_image_surface_get_height(s), 240);
  FramePainter painter(scene, 320, 240);
  painter.paint(12 / 20.0);
  const Picture want = painter.picture();
  const unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  int differ = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const uint32_t v = reinterpret_cast<const uint32_t*>(data + y * stride)[x];
      const uint8_t* w = want.pixel(x, y);
      differ += ((v >> 16) & 255) != w[0] || ((v >> 8) & 255) != w[1] || (v & 255) != w[2];
    }
  cairo_surface_destroy(s);
  EXPECT_EQ(differ, 0);
  // Another frame is another picture.
  painter.paint(0.0);
  EXPECT_NE(painter.picture().rgb, want.rgb);
  o.frame = 30;
  EXPECT_EQ(test::error_code_of([&] { render_to_file(scene, d + "/late.png", o); }),
            ErrorCode::kInvalidInput);
  EXPECT_FALSE(fs::exists(d + "/late.png"));
}

TEST(RenderOutput, GifHasEveryFrameTheDelaysAndTheFirstPicture) {
  const std::string d = test::temp_dir("render_gif");
  const RenderScene scene = walk_scene(41);  // 2 s at 20 fps
  RenderOptions o;
  o.width = 240;
  o.height = 180;
  const RenderStats st = render_to_file(scene, d + "/a.gif", o);
  EXPECT_EQ(st.frames, 41);
  EXPECT_EQ(st.bytes, fs::file_size(d + "/a.gif"));
  int err = 0;
  GifFileType* gif = DGifOpenFileName((d + "/a.gif").c_str(), &err);
  ASSERT_NE(gif, nullptr) << GifErrorString(err);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->SWidth, 240);
  EXPECT_EQ(gif->SHeight, 180);
  EXPECT_EQ(gif->ImageCount, 41);
  ASSERT_NE(gif->SColorMap, nullptr);
  EXPECT_LE(gif->SColorMap->ColorCount, 256);
  int total_cs = 0;
  for (int i = 0; i < gif->ImageCount; ++i) {
    GraphicsControlBlock gcb;
    ASSERT_EQ(DGifSavedExtensionToGCB(gif, i, &gcb), GIF_OK);
    EXPECT_EQ(gcb.DelayTime, 5);
    total_cs += gcb.DelayTime;
  }
  EXPECT_EQ(total_cs, 205);
  // The first frame covers the picture; decoded, it is the painter's frame 0 up to the palette.
  const SavedImage& f0 = gif->SavedImages[0];
  ASSERT_EQ(f0.ImageDesc.Width, 240);
  ASSERT_EQ(f0.ImageDesc.Height, 180);
  FramePainter painter(scene, 240, 180);
  painter.paint(0.0);
  const Picture want = painter.picture();
  double err_sum = 0;
  for (int i = 0; i < 240 * 180; ++i) {
    const GifColorType c = gif->SColorMap->Colors[f0.RasterBits[i]];
    err_sum += std::abs(c.Red - want.rgb[3 * i]) + std::abs(c.Green - want.rgb[3 * i + 1]) +
               std::abs(c.Blue - want.rgb[3 * i + 2]);
  }
  EXPECT_LT(err_sum / (240.0 * 180 * 3), 3.0);
  // Later frames are the changed rectangles only, unchanged pixels transparent: played back
  // (each drawn over the last), they end on the painter's last frame.
  EXPECT_LT(gif->SavedImages[20].ImageDesc.Width * gif->SavedImages[20].ImageDesc.Height,
            240 * 180);
  std::vector<int> screen(f0.RasterBits, f0.RasterBits + 240 * 180);
  for (int i = 1; i < gif->ImageCount; ++i) {
    const SavedImage& f = gif->SavedImages[i];
    GraphicsControlBlock gcb;
    DGifSavedExtensionToGCB(gif, i, &gcb);
    EXPECT_EQ(gcb.DisposalMode, DISPOSE_DO_NOT);
    for (int y = 0; y < f.ImageDesc.Height; ++y)
      for (int x = 0; x < f.ImageDesc.Width; ++x) {
        const int c = f.RasterBits[y * f.ImageDesc.Width + x];
        if (c != gcb.TransparentColor)
          screen[(f.ImageDesc.Top + y) * 240 + f.ImageDesc.Left + x] = c;
      }
  }
  painter.paint(40 / 20.0);
  const Picture last = painter.picture();
  err_sum = 0;
  for (int i = 0; i < 240 * 180; ++i) {
    const GifColorType c = gif->SColorMap->Colors[screen[i]];
    err_sum += std::abs(c.Red - last.rgb[3 * i]) + std::abs(c.Green - last.rgb[3 * i + 1]) +
               std::abs(c.Blue - last.rgb[3 * i + 2]);
  }
  EXPECT_LT(err_sum / (240.0 * 180 * 3), 3.0);
  DGifCloseFile(gif, &err);
}

TEST(RenderOutput, Mp4ProbesAsOneVideoStreamOfEveryFrame) {
  const std::string d = test::temp_dir("render_mp4");
  const RenderScene scene = walk_scene(41);
  RenderOptions o;
  o.width = 240;
  o.height = 180;
  o.fps = 10;  // half the motion's rate: 2 s -> 21 frames
  const RenderStats st = render_to_file(scene, d + "/a.mp4", o);
  EXPECT_EQ(st.frames, 21);
  const bool have_x264 = avcodec_find_encoder_by_name("libx264") != nullptr;
  EXPECT_EQ(st.codec, have_x264 ? "h264" : "mpeg4");

  AVFormatContext* fmt = nullptr;
  ASSERT_EQ(avformat_open_input(&fmt, (d + "/a.mp4").c_str(), nullptr, nullptr), 0);
  ASSERT_GE(avformat_find_stream_info(fmt, nullptr), 0);
  ASSERT_EQ(fmt->nb_streams, 1u);
  const AVStream* v = fmt->streams[0];
  EXPECT_EQ(v->codecpar->codec_type, AVMEDIA_TYPE_VIDEO);
  EXPECT_EQ(v->codecpar->codec_id, have_x264 ? AV_CODEC_ID_H264 : AV_CODEC_ID_MPEG4);
  EXPECT_EQ(v->codecpar->width, 240);
  EXPECT_EQ(v->codecpar->height, 180);
  EXPECT_EQ(v->nb_frames, 21);
  EXPECT_NEAR(av_q2d(v->avg_frame_rate), 10.0, 1e-6);
  EXPECT_NEAR(v->duration * av_q2d(v->time_base), 2.1, 1e-6);  // 21 frames of 0.1 s
  int packets = 0;
  AVPacket* pkt = av_packet_alloc();
  while (av_read_frame(fmt, pkt) >= 0) {
    packets += pkt->stream_index == 0;
    av_packet_unref(pkt);
  }
  av_packet_free(&pkt);
  EXPECT_EQ(packets, 21);
  avformat_close_input(&fmt);
}

TEST(RenderOutput, BadOptionsAreRejectedBeforeAnythingIsWritten) {
  const std::string d = test::temp_dir("render_bad");
  const RenderScene scene = walk_scene(5);
  auto code = [&](const std::string& name, RenderOptions o) {
    return test::error_code_of([&] { render_to_file(scene, d + "/" + name, o); });
  };
  RenderOptions ok;
  ok.width = 160;
  ok.height = 120;
  EXPECT_EQ(code("a.avi", ok), ErrorCode::kInvalidInput);
  EXPECT_EQ(code("noext", ok), ErrorCode::kInvalidInput);
  EXPECT_EQ(code("no/such/dir/a.gif", ok), ErrorCode::kInvalidInput);
  RenderOptions odd = ok;
  odd.width = 161;
  EXPECT_EQ(code("odd.mp4", odd), ErrorCode::kInvalidInput);
  RenderOptions tiny = ok;
  tiny.height = 10;
  EXPECT_EQ(code("tiny.png", tiny), ErrorCode::kInvalidInput);
  RenderOptions fast = ok;
  fast.fps = 60;
  EXPECT_EQ(code("fast.gif", fast), ErrorCode::kInvalidInput);
  RenderOptions frame = ok;
  frame.frame = 2;
  EXPECT_EQ(code("frame.gif", frame), ErrorCode::kInvalidInput);
  EXPECT_TRUE(fs::is_empty(d));
  // The extension decides, in any case.
  EXPECT_EQ(picture_format_from_path("x/A.GIF"), PictureFormat::kGif);
  EXPECT_EQ(picture_format_from_path("b.Mp4"), PictureFormat::kMp4);
}

TEST(RenderOutput, OurBvhReadsBackAsTheSameMotion) {
  const std::string d = test::temp_dir("render_bvh");
  const Motion m = motion::make_synthetic_motion("walk", 30);
  save_motion_files(m, {d + "/w.bvh"});
  const Motion b = load_motion_file(d + "/w.bvh");
  ASSERT_EQ(b.n_frames, 30);
  EXPECT_DOUBLE_EQ(b.fps, 20.0);
  double joint_err = 0, rot_err = 0;
  for (size_t i = 0; i < m.joints.size(); ++i)
    joint_err = std::max(joint_err, std::abs(m.joints[i] - b.joints[i]));
  for (size_t i = 0; i < m.poses.size(); i += 3) {
    const auto ra = motion::axis_angle_to_matrix({m.poses[i], m.poses[i + 1], m.poses[i + 2]});
    const auto rb = motion::axis_angle_to_matrix({b.poses[i], b.poses[i + 1], b.poses[i + 2]});
    for (int k = 0; k < 9; ++k) rot_err = std::max(rot_err, std::abs(ra.m[k] - rb.m[k]));
  }
  std::printf("[ bvh     ] BVH round trip: joints within %.2g m, rotations within %.2g\n",
              joint_err, rot_err);
  EXPECT_LT(joint_err, 0.02);  // the writer's fixed-bone tolerance (io/motion_files.cpp)
  EXPECT_LT(rot_err, 1e-3);
  // A BVH of another skeleton is refused by name.
  const std::string other =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End "
      "Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0\n";
  {
    FILE* f = std::fopen((d + "/other.bvh").c_str(), "w");
    std::fputs(other.c_str(), f);
    std::fclose(f);
  }
  EXPECT_EQ(test::error_code_of([&] { load_motion_file(d + "/other.bvh"); }), ErrorCode::kFormat);
}

TEST(RenderCli, RendersAMotionFileAndRejectsBadOptionsWithStatusTwo) {
  const std::string d = test::temp_dir("render_cli");
  save_motion_files(motion::make_synthetic_motion("walk", 20), {d + "/w.json", d + "/w.bvh"});
  const std::string tl = d + "/t.txt";
  {
    FILE* f = std::fopen(tl.c_str(), "w");
    std::fputs("walking forward # 0.0 # 1.0 # legs\n", f);
    std::fclose(f);
  }
  // Each run loads the whole program (seconds): one good run, three refusals; the library tests
  // above cover every option.
  EXPECT_EQ(test::run_stmc("render " + d + "/w.bvh -o " + d +
                           "/w.png --size 160x120 --frame 3 --timeline " + tl + " --compare " + d +
                           "/w.json --name A --name B"),
            0);
  EXPECT_TRUE(fs::exists(d + "/w.png"));
  const int before = static_cast<int>(std::distance(fs::directory_iterator(d), {}));
  EXPECT_EQ(test::run_stmc("render " + d + "/w.json -o " + d + "/w.avi"), 2);
  EXPECT_EQ(test::run_stmc("render " + d + "/w.json -o " + d + "/x.gif --size big"), 2);
  EXPECT_EQ(test::run_stmc("render " + d + "/w.json -o " + d + "/x.gif --mode sinc"), 2);
  EXPECT_EQ(static_cast<int>(std::distance(fs::directory_iterator(d), {})), before);
}
