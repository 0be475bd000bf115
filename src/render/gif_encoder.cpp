#include "render/gif_encoder.h"

#include <gif_lib.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "stmc/error.h"

namespace stmc::render {

namespace {

int append_bytes(GifFileType* gif, const GifByteType* data, int length) {
  static_cast<std::string*>(gif->UserData)
      ->append(reinterpret_cast<const char*>(data), static_cast<size_t>(length));
  return length;
}

[[noreturn]] void gif_failed(const char* what, int error) {
  const char* msg = GifErrorString(error);
  throw_internal(std::string("render: giflib ") + what + " failed: " + (msg ? msg : "unknown"));
}

}  // namespace

struct GifEncoder::Impl {
  int width = 0, height = 0;
  double fps = 20;
  Palette palette;
  std::string bytes;
  GifFileType* gif = nullptr;
  ColorMapObject* map = nullptr;
  std::vector<uint8_t> previous;  // [H, W] indices of the last frame
  std::vector<uint8_t> current;
  std::vector<uint8_t> line;  // one row of the frame written, with transparent pixels
  int transparent = 0;        // the palette index that keeps the previous frame's pixel
  int n_frames = 0;

  ~Impl() {
    if (gif) {
      int err = 0;
      EGifCloseFile(gif, &err);
    }
    if (map) GifFreeMapObject(map);
  }

  void check(int rc, const char* what) const {
    if (rc != GIF_OK) gif_failed(what, gif ? gif->Error : 0);
  }
};

GifEncoder::GifEncoder(int width, int height, double fps, Palette palette)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.width = width;
  s.height = height;
  s.fps = fps;
  s.palette = std::move(palette);
  if (s.palette.size() > kMaxPaletteColours)
    throw_internal("GifEncoder: the palette has more than 255 colours");
  s.transparent = s.palette.size();
  // giflib wants a power-of-two map size; the transparent index needs one entry.
  const int map_size = 1 << GifBitSize(s.palette.size() + 1);
  std::vector<GifColorType> colours(static_cast<size_t>(map_size), GifColorType{0, 0, 0});
  for (int i = 0; i < s.palette.size(); ++i) {
    const auto& c = s.palette.colour(i);
    colours[static_cast<size_t>(i)] = {c[0], c[1], c[2]};
  }
  s.map = GifMakeMapObject(map_size, colours.data());
  if (!s.map) throw_internal("render: giflib could not make a colour map");
  int err = 0;
  s.gif = EGifOpen(&s.bytes, append_bytes, &err);
  if (!s.gif) gif_failed("open", err);
  EGifSetGifVersion(s.gif, true);
  s.check(EGifPutScreenDesc(s.gif, width, height, 8, 0, s.map), "screen descriptor");
  // Loop forever: NETSCAPE2.0 application extension, sub-block {1, loop count 0 (LE16)}.
  s.check(EGifPutExtensionLeader(s.gif, APPLICATION_EXT_FUNC_CODE), "loop extension");
  s.check(EGifPutExtensionBlock(s.gif, 11, "NETSCAPE2.0"), "loop extension");
  const unsigned char loop[3] = {1, 0, 0};
  s.check(EGifPutExtensionBlock(s.gif, 3, loop), "loop extension");
  s.check(EGifPutExtensionTrailer(s.gif), "loop extension");
}

GifEncoder::~GifEncoder() = default;

void GifEncoder::add_frame(const Picture& p) {
  Impl& s = *impl_;
  if (!s.gif) throw_internal("GifEncoder::add_frame after finish()");
  if (p.width != s.width || p.height != s.height)
    throw_internal("GifEncoder::add_frame: picture size differs from the GIF's");
  s.current.resize(static_cast<size_t>(s.width) * s.height);
  for (size_t i = 0; i < s.current.size(); ++i)
    s.current[i] = s.palette.index_of(p.rgb[3 * i], p.rgb[3 * i + 1], p.rgb[3 * i + 2]);

  // The changed rectangle (the whole picture for the first frame; one pixel when nothing
  // changed, as a frame must hold at least one).
  int x0 = 0, y0 = 0, x1 = s.width - 1, y1 = s.height - 1;
  if (s.n_frames > 0) {
    x0 = s.width;
    y0 = s.height;
    x1 = -1;
    y1 = -1;
    for (int y = 0; y < s.height; ++y) {
      const uint8_t* a = &s.current[static_cast<size_t>(y) * s.width];
      const uint8_t* b = &s.previous[static_cast<size_t>(y) * s.width];
      if (std::memcmp(a, b, static_cast<size_t>(s.width)) == 0) continue;
      y0 = std::min(y0, y);
      y1 = y;
      int l = 0, r = s.width - 1;
      while (a[l] == b[l]) ++l;
      while (a[r] == b[r]) --r;
      x0 = std::min(x0, l);
      x1 = std::max(x1, r);
    }
    if (x1 < 0) x0 = y0 = x1 = y1 = 0;
  }
  const int k = s.n_frames;
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime =
      static_cast<int>(std::lround(100.0 * (k + 1) / s.fps) - std::lround(100.0 * k / s.fps));
  gcb.TransparentColor = k > 0 ? s.transparent : NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  const size_t n = EGifGCBToExtension(&gcb, ext);
  s.check(EGifPutExtension(s.gif, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(n), ext),
          "graphics control");
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  s.check(EGifPutImageDesc(s.gif, x0, y0, w, h, false, nullptr), "image descriptor");
  s.line.resize(static_cast<size_t>(w));
  for (int y = y0; y <= y1; ++y) {
    const size_t row = static_cast<size_t>(y) * s.width + x0;
    for (int x = 0; x < w; ++x) {
      const uint8_t c = s.current[row + x];
      s.line[static_cast<size_t>(x)] =
          k > 0 && c == s.previous[row + x] ? static_cast<uint8_t>(s.transparent) : c;
    }
    s.check(EGifPutLine(s.gif, s.line.data(), w), "pixels");
  }
  s.previous.swap(s.current);
  ++s.n_frames;
}

std::string GifEncoder::finish() {
  Impl& s = *impl_;
  if (!s.gif) throw_internal("GifEncoder::finish called twice");
  int err = 0;
  const int rc = EGifCloseFile(s.gif, &err);
  s.gif = nullptr;  // closed (and freed) even when it failed
  if (rc != GIF_OK) gif_failed("close", err);
  return std::move(s.bytes);
}

}  // namespace stmc::render
