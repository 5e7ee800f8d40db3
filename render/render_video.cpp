#include "render/render_video.hpp"

#include <cmath>
#include <vector>

#include "render/gl_context.hpp"
#include "render/scene_renderer.hpp"

namespace nmpc {

long VideoFrameCount(const RunRecording& rec, int fps) {
  return std::lround(rec.duration_s() * fps);
}

void RenderVideo(const RunRecording& rec, const std::string& out_file, const RenderVideoOptions& o) {
  // The context first: without it there is nothing to encode, and no file is opened.
  OffscreenContext ctx(o.video.width, o.video.height, o.gl_major, o.gl_minor);
  SceneRenderer scene(ctx, rec);
  VideoEncoder enc(out_file, o.video);
  const long frames = VideoFrameCount(rec, o.video.fps);
  std::vector<std::uint8_t> frame(static_cast<size_t>(o.video.width) * static_cast<size_t>(o.video.height) * 4);
  for (long i = 0; i < frames; ++i) {
    scene.Draw(static_cast<double>(i) / o.video.fps);
    scene.ReadFrame(frame.data());
    enc.AddFrame(frame.data(), RowOrder::kBottomToTop);
    if (o.progress && (i % 15 == 0 || i + 1 == frames)) o.progress(static_cast<double>(i + 1) / static_cast<double>(frames));
  }
  enc.Close();
}

}  // namespace nmpc
