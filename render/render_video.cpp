#include "render/render_video.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>

#include "render/frame_queue.hpp"
#include "render/gl_context.hpp"

namespace nmpc {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

long VideoFrameCount(const RunRecording& rec, int fps) {
  return std::lround(rec.duration_s() * fps);
}

RenderVideoTimes RenderVideo(const RunRecording& rec, const std::string& out_file, const RenderVideoOptions& o) {
  const auto start = Clock::now();
  // The context first: without it there is nothing to encode, and no file is opened.
  OffscreenContext ctx(o.video.width, o.video.height, o.gl_major, o.gl_minor);
  SceneRenderer scene(ctx, rec);
  VideoEncoder enc(out_file, o.video);
  const long frames = VideoFrameCount(rec, o.video.fps);
  RenderVideoTimes times;
  times.frames = frames;

  // Encoding thread: the queue's frames in order, until the drawer finishes.
  FrameQueue queue(std::max(o.queue_frames, 1), static_cast<size_t>(o.video.width) * static_cast<size_t>(o.video.height) * 4);
  std::exception_ptr encode_error;
  std::thread encoder([&] {
    try {
      while (const std::uint8_t* frame = queue.AcquireFilled()) {
        enc.AddFrame(frame, RowOrder::kBottomToTop);
        queue.ReleaseFilled();
      }
    } catch (...) {
      encode_error = std::current_exception();
      queue.Abort();
    }
  });
  // Whatever ends the drawing, the encoder stops and is joined before `enc` goes.
  struct Join {
    FrameQueue& q;
    std::thread& t;
    bool drained = false;
    ~Join() {
      if (!drained) q.Abort();
      if (t.joinable()) t.join();
    }
  } join{queue, encoder};

  DrawTimes* phases = o.profile_phases ? &times.draw : nullptr;
  for (long i = 0; i < frames; ++i) {
    const auto t0 = Clock::now();
    std::uint8_t* slot = queue.AcquireFree();
    if (!slot) break;  // the encoder failed; its error is thrown below
    const auto t1 = Clock::now();
    times.wait_s += std::chrono::duration<double>(t1 - t0).count();
    scene.Draw(static_cast<double>(i) / o.video.fps, phases);
    scene.ReadFrame(slot, phases);
    queue.PushFilled();
    times.draw_s += Since(t1);
    if (o.progress && (i % 15 == 0 || i + 1 == frames)) o.progress(static_cast<double>(i + 1) / static_cast<double>(frames));
  }
  queue.Finish();
  join.drained = true;
  encoder.join();
  if (encode_error) std::rethrow_exception(encode_error);
  enc.Close();
  times.encoder = enc.times();
  times.total_s = Since(start);
  return times;
}

}  // namespace nmpc
