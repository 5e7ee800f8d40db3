#pragma once
// A run folder to an MP4: frames at the video's own frame times t = i / fps,
// the run's state interpolated there, so that the video's time is the run's.
//
// Two threads share the work: this one draws each frame (OpenGL, whose
// llvmpipe rasterises on threads of its own) and reads it back into a slot
// of a bounded queue; an encoding thread converts it to yuv420p and hands it
// to x264. Frame k is encoded while frame k + 1 is drawn.

#include <functional>
#include <string>

#include "render/run_recording.hpp"
#include "render/scene_renderer.hpp"
#include "render/video_encoder.hpp"

namespace nmpc {

struct RenderVideoOptions {
  VideoOptions video;
  int gl_major = 4, gl_minor = 5;
  int queue_frames = 3;  // frames drawn ahead of the encoder, at most
  // Finish every drawing phase before the next to time it (DrawTimes); for
  // the profile only: it keeps llvmpipe's threads from overlapping phases.
  bool profile_phases = false;
  std::function<void(double fraction)> progress;
};

// Where a video's time went: each stage's wall time summed over the frames,
// in the thread that runs it.
struct RenderVideoTimes {
  long frames = 0;
  DrawTimes draw;          // drawing thread; with profile_phases, phase by phase
  double draw_s = 0.0;     // drawing thread: Draw and ReadFrame
  double wait_s = 0.0;     // drawing thread: waiting for a free slot
  EncoderTimes encoder;    // encoding thread
  double total_s = 0.0;    // the whole call
};

// Renders `rec` to `out_file` (written under a temporary name, renamed at the
// end). Throws RenderError with a message that says what is missing.
RenderVideoTimes RenderVideo(const RunRecording& rec, const std::string& out_file, const RenderVideoOptions& options);

// Frames of a video of the run: duration x fps, rounded.
long VideoFrameCount(const RunRecording& rec, int fps);

}  // namespace nmpc
