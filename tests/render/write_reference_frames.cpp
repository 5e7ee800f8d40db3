// Writes the reference frames of the picture test (render_picture_test):
// ten frames of a video of the fixture run, decoded and stored as PNG (RGB,
// lossless). The committed frames are of the video made by the renderer of
// commit f29f99c, so that the test compares with a picture that no change
// of the renderer moves:
//   testbench render tests/render/data/swing_up_4s --out /tmp/ref.mp4   # 1280x720, 30 fps
//   write_reference_frames /tmp/ref.mp4 tests/render/data/reference_frames

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/opt.h>
}

#include <fmt/format.h>

#include "tests/render/reference_frames.hpp"
#include "tests/render/video_probe.hpp"

namespace {

bool WritePng(const nmpc::RgbImage& img, const std::string& path) {
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_PNG);
  if (!codec) return false;
  AVCodecContext* c = avcodec_alloc_context3(codec);
  c->width = img.width;
  c->height = img.height;
  c->pix_fmt = AV_PIX_FMT_RGB24;
  c->time_base = AVRational{1, 1};
  c->compression_level = 9;
  av_opt_set(c->priv_data, "pred", "mixed", 0);  // the smallest files
  bool ok = avcodec_open2(c, codec, nullptr) == 0;
  AVFrame* f = av_frame_alloc();
  AVPacket* pkt = av_packet_alloc();
  if (ok) {
    f->format = AV_PIX_FMT_RGB24;
    f->width = img.width;
    f->height = img.height;
    f->data[0] = const_cast<std::uint8_t*>(img.rgb.data());
    f->linesize[0] = 3 * img.width;
    ok = avcodec_send_frame(c, f) == 0 && avcodec_send_frame(c, nullptr) == 0 && avcodec_receive_packet(c, pkt) == 0;
  }
  if (ok) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(pkt->data), pkt->size);
    ok = static_cast<bool>(out);
  }
  av_packet_free(&pkt);
  av_frame_free(&f);
  avcodec_free_context(&c);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_reference_frames VIDEO.mp4 OUT_DIR\n");
    return 2;
  }
  const std::string video = argv[1], out_dir = argv[2];
  const nmpc::VideoProbe all = nmpc::ProbeVideo(video);
  if (!all.opened || all.width != nmpc::kReferenceWidth || all.height != nmpc::kReferenceHeight ||
      std::abs(all.fps - nmpc::kReferenceFps) > 1e-9) {
    std::fprintf(stderr, "write_reference_frames: %s is not a %dx%d video at %d fps\n", video.c_str(),
                 nmpc::kReferenceWidth, nmpc::kReferenceHeight, nmpc::kReferenceFps);
    return 2;
  }
  const std::vector<long> picks = nmpc::ReferenceFrameIndices(all.decoded_frames);
  const nmpc::VideoProbe v = nmpc::ProbeVideo(video, picks);
  std::filesystem::create_directories(out_dir);
  for (long i : picks) {
    const auto it = v.frames.find(i);
    const std::string path = out_dir + "/" + nmpc::ReferenceFrameName(i);
    if (it == v.frames.end() || !WritePng(it->second, path)) {
      std::fprintf(stderr, "write_reference_frames: cannot write %s\n", path.c_str());
      return 1;
    }
    std::printf("%s\n", path.c_str());
  }
  return 0;
}
