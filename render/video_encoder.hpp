#pragma once
// H.264 in an MP4 through libavcodec/libavformat: yuv420p, the index (moov)
// at the front so that a browser can play the file while it loads. Frames go
// in as RGBA, rows in either order. The file is written under a temporary
// name and renamed by Close(); a destroyed, unclosed encoder removes it.

#include <cstdint>
#include <memory>
#include <string>

#include "render/gl_context.hpp"

namespace nmpc {

struct VideoOptions {
  int width = 1280;
  int height = 720;
  int fps = 30;
  std::string codec = "libx264";
  int crf = 23;
  std::string preset = "veryfast";
  int threads = 0;  // x264's threads; 0: its own choice for the machine's cores
};

enum class RowOrder { kTopToBottom, kBottomToTop };

// Wall time of each stage, summed over the frames added so far.
struct EncoderTimes {
  double convert_s = 0.0;  // RGBA to yuv420p (libswscale)
  double encode_s = 0.0;   // libx264 and the MP4 muxer
};

class VideoEncoder {
 public:
  // Throws RenderError when the codec or the file cannot be opened.
  VideoEncoder(const std::string& path, const VideoOptions& options);
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // Both throw RenderError, naming the file, when encoding or a write
  // fails; the encoder then removes the file when it is destroyed.
  void AddFrame(const std::uint8_t* rgba, RowOrder rows = RowOrder::kTopToBottom);
  void Close();  // flushes, writes the index, closes the file, renames it to `path`
  long frames() const { return frames_; }
  const EncoderTimes& times() const { return times_; }

 private:
  struct Av;
  std::unique_ptr<Av> av_;
  std::string path_, tmp_path_;
  long frames_ = 0;
  bool closed_ = false;
  EncoderTimes times_;
};

}  // namespace nmpc
