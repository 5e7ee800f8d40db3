#include "render/video_encoder.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

namespace nmpc {

namespace {
std::string AvError(int e) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(e, buf, sizeof buf);
  return buf;
}
}  // namespace

struct VideoEncoder::Av {
  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  SwsContext* sws = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* pkt = nullptr;
  bool header = false;
  ~Av() {
    if (pkt) av_packet_free(&pkt);
    if (frame) av_frame_free(&frame);
    if (sws) sws_freeContext(sws);
    if (enc) avcodec_free_context(&enc);
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
  }
};

VideoEncoder::VideoEncoder(const std::string& path, const VideoOptions& o)
    : av_(std::make_unique<Av>()), path_(path), tmp_path_(path + ".part.mp4") {
  av_log_set_level(AV_LOG_ERROR);  // libx264 prints its settings at info level
  if (o.width % 2 || o.height % 2) throw RenderError("video: width and height must be even for yuv420p");
  if (o.fps < 1 || o.fps > 240) throw RenderError("video: fps must lie in [1, 240]");
  const AVCodec* codec = avcodec_find_encoder_by_name(o.codec.c_str());
  if (!codec) {
    throw RenderError(fmt::format("video: no encoder '{}' in this libavcodec (Debian's libavcodec59 "
                                  "provides libx264)", o.codec));
  }
  int e = avformat_alloc_output_context2(&av_->fmt, nullptr, "mp4", tmp_path_.c_str());
  if (e < 0 || !av_->fmt) throw RenderError("video: cannot set up an MP4 muxer: " + AvError(e));
  av_->enc = avcodec_alloc_context3(codec);
  AVCodecContext* c = av_->enc;
  c->width = o.width;
  c->height = o.height;
  c->time_base = AVRational{1, o.fps};
  c->framerate = AVRational{o.fps, 1};
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->gop_size = 2 * o.fps;
  c->max_b_frames = 2;
  if (av_->fmt->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  c->thread_count = o.threads;
  av_opt_set(c->priv_data, "preset", o.preset.c_str(), 0);
  av_opt_set(c->priv_data, "crf", std::to_string(o.crf).c_str(), 0);
  if ((e = avcodec_open2(c, codec, nullptr)) < 0) throw RenderError("video: cannot open the encoder: " + AvError(e));
  av_->stream = avformat_new_stream(av_->fmt, nullptr);
  av_->stream->time_base = c->time_base;
  avcodec_parameters_from_context(av_->stream->codecpar, c);
  if ((e = avio_open(&av_->fmt->pb, tmp_path_.c_str(), AVIO_FLAG_WRITE)) < 0) {
    throw RenderError(fmt::format("video: cannot write {}: {}", tmp_path_, AvError(e)));
  }
  AVDictionary* opts = nullptr;
  av_dict_set(&opts, "movflags", "+faststart", 0);  // the index at the front
  // Each packet to the file as it comes, so that a failing write shows at
  // that packet; without it the whole stream reaches the file only with
  // the index (the same bytes either way).
  av_dict_set(&opts, "flush_packets", "1", 0);
  e = avformat_write_header(av_->fmt, &opts);
  av_dict_free(&opts);
  if (e < 0) {
    std::filesystem::remove(tmp_path_);
    throw RenderError(fmt::format("video: cannot write the MP4 header to {}: {}", tmp_path_, AvError(e)));
  }
  av_->header = true;
  av_->frame = av_frame_alloc();
  av_->frame->format = AV_PIX_FMT_YUV420P;
  av_->frame->width = o.width;
  av_->frame->height = o.height;
  av_frame_get_buffer(av_->frame, 0);
  av_->pkt = av_packet_alloc();
  av_->sws = sws_getContext(o.width, o.height, AV_PIX_FMT_RGBA, o.width, o.height, AV_PIX_FMT_YUV420P,
                            SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!av_->sws) throw RenderError("video: no RGBA to yuv420p conversion");
}

VideoEncoder::~VideoEncoder() {
  if (!closed_) {
    av_.reset();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);  // never leave a half-written file
  }
}

// The encoder's packets into the file; a failed write names the file.
static void Drain(AVCodecContext* c, AVFormatContext* f, AVStream* s, AVPacket* pkt, const std::string& file) {
  while (avcodec_receive_packet(c, pkt) == 0) {
    if (pkt->duration <= 0) pkt->duration = 1;  // one frame: the last one counts in the duration too
    av_packet_rescale_ts(pkt, c->time_base, s->time_base);
    pkt->stream_index = s->index;
    int e = av_interleaved_write_frame(f, pkt);
    // A failed write of the I/O buffer is kept in pb->error: read it
    // whatever the muxer returned.
    if (e >= 0 && f->pb->error < 0) e = f->pb->error;
    if (e < 0) throw RenderError(fmt::format("video: cannot write {}: {}", file, AvError(e)));
  }
}

void VideoEncoder::AddFrame(const std::uint8_t* rgba, RowOrder rows) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  AVCodecContext* c = av_->enc;
  av_frame_make_writable(av_->frame);
  // Rows bottom to top: start at the last and step backwards.
  const bool up = rows == RowOrder::kBottomToTop;
  const std::uint8_t* src[1] = {up ? rgba + static_cast<std::ptrdiff_t>(4 * c->width) * (c->height - 1) : rgba};
  const int stride[1] = {up ? -4 * c->width : 4 * c->width};
  sws_scale(av_->sws, src, stride, 0, c->height, av_->frame->data, av_->frame->linesize);
  const auto t1 = Clock::now();
  av_->frame->pts = frames_++;
  const int e = avcodec_send_frame(c, av_->frame);
  if (e < 0) throw RenderError("video: encoding a frame failed: " + AvError(e));
  Drain(c, av_->fmt, av_->stream, av_->pkt, tmp_path_);
  const auto t2 = Clock::now();
  times_.convert_s += std::chrono::duration<double>(t1 - t0).count();
  times_.encode_s += std::chrono::duration<double>(t2 - t1).count();
}

void VideoEncoder::Close() {
  const auto t0 = std::chrono::steady_clock::now();
  avcodec_send_frame(av_->enc, nullptr);
  Drain(av_->enc, av_->fmt, av_->stream, av_->pkt, tmp_path_);
  times_.encode_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int e = av_write_trailer(av_->fmt);
  if (e < 0) throw RenderError(fmt::format("video: cannot write the MP4 index to {}: {}", tmp_path_, AvError(e)));
  // What is still buffered goes out on the close. The flush's own error is
  // read before it: avio_closep reports only that of close(2).
  avio_flush(av_->fmt->pb);
  e = av_->fmt->pb->error;
  const int closed = avio_closep(&av_->fmt->pb);
  if (e >= 0) e = closed;
  // Any throw here leaves closed_ false: the destructor removes the file.
  if (e < 0) throw RenderError(fmt::format("video: cannot write {}: {}", tmp_path_, AvError(e)));
  av_.reset();
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw RenderError(fmt::format("video: cannot rename {} to {}: {}", tmp_path_, path_, ec.message()));
  closed_ = true;
}

}  // namespace nmpc
