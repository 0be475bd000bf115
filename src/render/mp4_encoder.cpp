#include "render/mp4_encoder.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cstring>

#include "stmc/error.h"

namespace stmc::render {

namespace {

[[noreturn]] void av_failed(const char* what, int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(err, buf, sizeof buf);
  throw_internal(std::string("render: FFmpeg ") + what + " failed: " + buf);
}

// A growing byte buffer with a write position, behind the muxer's AVIOContext (the MP4 muxer
// seeks back to patch box sizes).
struct MemoryFile {
  std::string bytes;
  size_t pos = 0;
};

#if LIBAVFORMAT_VERSION_MAJOR >= 61
int memory_write(void* opaque, const uint8_t* buf, int size) {
#else
int memory_write(void* opaque, uint8_t* buf, int size) {
#endif
  auto* f = static_cast<MemoryFile*>(opaque);
  const auto n = static_cast<size_t>(size);
  if (f->pos + n > f->bytes.size()) f->bytes.resize(f->pos + n);
  std::memcpy(&f->bytes[f->pos], buf, n);
  f->pos += n;
  return size;
}

int64_t memory_seek(void* opaque, int64_t offset, int whence) {
  auto* f = static_cast<MemoryFile*>(opaque);
  int64_t base = 0;
  switch (whence & ~AVSEEK_FORCE) {
    case AVSEEK_SIZE:
      return static_cast<int64_t>(f->bytes.size());
    case SEEK_SET:
      base = 0;
      break;
    case SEEK_CUR:
      base = static_cast<int64_t>(f->pos);
      break;
    case SEEK_END:
      base = static_cast<int64_t>(f->bytes.size());
      break;
    default:
      return AVERROR(EINVAL);
  }
  if (base + offset < 0) return AVERROR(EINVAL);
  f->pos = static_cast<size_t>(base + offset);
  return static_cast<int64_t>(f->pos);
}

}  // namespace

struct Mp4Encoder::Impl {
  int width = 0, height = 0, fps = 20;
  MemoryFile file;
  AVFormatContext* fmt = nullptr;
  AVIOContext* io = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  SwsContext* sws = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  std::string codec;
  int64_t next_pts = 0;
  bool finished = false;

  ~Impl() {
    if (sws) sws_freeContext(sws);
    if (frame) av_frame_free(&frame);
    if (packet) av_packet_free(&packet);
    if (enc) avcodec_free_context(&enc);
    if (fmt) avformat_free_context(fmt);
    if (io) {
      av_freep(&io->buffer);
      avio_context_free(&io);
    }
  }

  // Moves every packet the encoder has ready into the muxer.
  void drain() {
    for (;;) {
      const int rc = avcodec_receive_packet(enc, packet);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0) av_failed("encoding", rc);
      av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int wr = av_interleaved_write_frame(fmt, packet);  // takes the packet's data
      if (wr < 0) av_failed("muxing", wr);
    }
  }
};

Mp4Encoder::Mp4Encoder(int width, int height, int fps, int threads)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  if (width % 2 || height % 2)
    throw_invalid("MP4 needs an even width and height (yuv420p), not " + std::to_string(width) +
                  "x" + std::to_string(height));
  if (fps < 1 || fps > 120) throw_invalid("MP4 frame rate must be 1 to 120 fps");
  s.width = width;
  s.height = height;
  s.fps = fps;
  // libx264 and the muxer print informational lines on stderr; keep the CLI's output ours.
  av_log_set_level(AV_LOG_ERROR);

  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  s.codec = "h264";
  if (!codec) {
    codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
    s.codec = "mpeg4";
  }
  if (!codec) throw_internal("render: this FFmpeg has neither an H.264 nor an MPEG-4 encoder");

  int rc = avformat_alloc_output_context2(&s.fmt, nullptr, "mp4", nullptr);
  if (rc < 0 || !s.fmt) av_failed("MP4 muxer", rc);
  s.stream = avformat_new_stream(s.fmt, nullptr);
  s.enc = avcodec_alloc_context3(codec);
  s.packet = av_packet_alloc();
  s.frame = av_frame_alloc();
  if (!s.stream || !s.enc || !s.packet || !s.frame) throw_internal("render: FFmpeg out of memory");
  s.enc->width = width;
  s.enc->height = height;
  s.enc->time_base = AVRational{1, fps};
  s.enc->framerate = AVRational{fps, 1};
  s.enc->pix_fmt = AV_PIX_FMT_YUV420P;
  s.enc->gop_size = 2 * fps;
  s.enc->thread_count = std::max(0, threads);
  if (s.codec == "h264") {
    // Flat-colour drawings compress well; CRF 23 is x264's default quality.
    av_opt_set(s.enc->priv_data, "preset", "medium", 0);
    av_opt_set(s.enc->priv_data, "crf", "23", 0);
  } else {
    s.enc->flags |= AV_CODEC_FLAG_QSCALE;
    s.enc->global_quality = FF_QP2LAMBDA * 4;
    s.enc->max_b_frames = 0;
  }
  if (s.fmt->oformat->flags & AVFMT_GLOBALHEADER) s.enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  rc = avcodec_open2(s.enc, codec, nullptr);
  if (rc < 0) av_failed("opening the encoder", rc);
  rc = avcodec_parameters_from_context(s.stream->codecpar, s.enc);
  if (rc < 0) av_failed("stream parameters", rc);
  s.stream->time_base = s.enc->time_base;
  s.stream->avg_frame_rate = s.enc->framerate;

  constexpr int kIoBuffer = 1 << 16;
  auto* buf = static_cast<unsigned char*>(av_malloc(kIoBuffer));
  if (!buf) throw_internal("render: FFmpeg out of memory");
  s.io = avio_alloc_context(buf, kIoBuffer, 1, &s.file, nullptr, memory_write, memory_seek);
  if (!s.io) {
    av_free(buf);
    throw_internal("render: FFmpeg out of memory");
  }
  s.fmt->pb = s.io;
  s.fmt->flags |= AVFMT_FLAG_CUSTOM_IO;
  rc = avformat_write_header(s.fmt, nullptr);
  if (rc < 0) av_failed("writing the MP4 header", rc);

  s.frame->format = AV_PIX_FMT_YUV420P;
  s.frame->width = width;
  s.frame->height = height;
  rc = av_frame_get_buffer(s.frame, 0);
  if (rc < 0) av_failed("frame buffer", rc);
  s.sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                         SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (!s.sws) throw_internal("render: libswscale could not convert RGB to yuv420p");
}

Mp4Encoder::~Mp4Encoder() = default;

std::string Mp4Encoder::codec_name() const {
  return impl_->codec;
}

void Mp4Encoder::add_frame(const Picture& p) {
  Impl& s = *impl_;
  if (s.finished) throw_internal("Mp4Encoder::add_frame after finish()");
  if (p.width != s.width || p.height != s.height)
    throw_internal("Mp4Encoder::add_frame: picture size differs from the video's");
  int rc = av_frame_make_writable(s.frame);
  if (rc < 0) av_failed("frame buffer", rc);
  const uint8_t* src[1] = {p.rgb.data()};
  const int src_stride[1] = {3 * p.width};
  sws_scale(s.sws, src, src_stride, 0, p.height, s.frame->data, s.frame->linesize);
  s.frame->pts = s.next_pts++;
  rc = avcodec_send_frame(s.enc, s.frame);
  if (rc < 0) av_failed("encoding", rc);
  s.drain();
}

std::string Mp4Encoder::finish() {
  Impl& s = *impl_;
  if (s.finished) throw_internal("Mp4Encoder::finish called twice");
  s.finished = true;
  int rc = avcodec_send_frame(s.enc, nullptr);  // flush
  if (rc < 0) av_failed("flushing the encoder", rc);
  s.drain();
  rc = av_write_trailer(s.fmt);
  if (rc < 0) av_failed("writing the MP4 trailer", rc);
  avio_flush(s.io);
  return std::move(s.file.bytes);
}

}  // namespace stmc::render
