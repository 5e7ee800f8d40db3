// The picture against the renderer's own truths: its frames at 1280x720
// against reference frames of the video the renderer made before it drew
// only what changes (tests/render/write_reference_frames.cpp says how they
// were made), by SSIM; and drawing only what changed against drawing every
// pixel, frame by frame. And a renderer leaves no GL object behind.

#include <gtest/gtest.h>

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "render/gl_context.hpp"
#include "render/render_video.hpp"
#include "render/scene_renderer.hpp"
#include "tests/render/reference_frames.hpp"
#include "tests/render/ssim.hpp"
#include "tests/render/video_probe.hpp"

namespace nmpc {
namespace {

const char* kFixture = "tests/render/data/swing_up_4s";
const char* kReferences = "tests/render/data/reference_frames";

RgbImage LoadPng(const std::string& path) {
  VideoProbe p = ProbeVideo(path, {0});
  if (p.frames.count(0) == 0) {
    ADD_FAILURE() << "cannot read " << path;
    return {};
  }
  return std::move(p.frames[0]);
}

TEST(Ssim, IsOneForTheSameImageAndFallsWithNoise) {
  RgbImage a;
  a.width = 64;
  a.height = 48;
  a.rgb.resize(64 * 48 * 3);
  for (int y = 0; y < a.height; ++y)  // smooth: a gradient
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < 3; ++c) a.rgb[static_cast<size_t>((y * a.width + x) * 3 + c)] = static_cast<std::uint8_t>(2 * x + y + 20 * c);
  EXPECT_DOUBLE_EQ(Ssim(a, a).all, 1.0);
  RgbImage b = a;
  std::srand(7);
  for (auto& v : b.rgb) v = static_cast<std::uint8_t>(std::clamp(v + std::rand() % 61 - 30, 0, 255));
  const SsimResult s = Ssim(a, b);
  EXPECT_LT(s.all, 0.9);
  EXPECT_GT(s.all, 0.0);
}

TEST(RenderPicture, VideoFramesMatchTheReferenceFrames) {
  const RunRecording rec = LoadRunRecording(kFixture);
  RenderVideoOptions o;
  o.video.width = kReferenceWidth;
  o.video.height = kReferenceHeight;
  o.video.fps = kReferenceFps;
  const std::string out = ::testing::TempDir() + "/render_picture_test.mp4";
  RenderVideo(rec, out, o);
  const long frames = VideoFrameCount(rec, o.video.fps);
  const std::vector<long> picks = ReferenceFrameIndices(frames);
  const VideoProbe v = ProbeVideo(out, picks);
  ASSERT_EQ(v.frames.size(), picks.size());
  double sum = 0.0, worst = 1.0;
  std::vector<RgbImage> refs;
  for (long i : picks) {
    refs.push_back(LoadPng(std::string(kReferences) + "/" + ReferenceFrameName(i)));
    ASSERT_EQ(refs.back().width, kReferenceWidth);
    ASSERT_EQ(refs.back().height, kReferenceHeight);
    const SsimResult s = Ssim(v.frames.at(i), refs.back());
    sum += s.all;
    worst = std::min(worst, s.all);
    RecordProperty("ssim_frame_" + std::to_string(i), std::to_string(s.all));
  }
  const double mean = sum / static_cast<double>(picks.size());
  std::printf("mean SSIM %.5f, lowest %.5f over %zu frames\n", mean, worst, picks.size());
  EXPECT_GE(mean, 0.97);
  // What the threshold tells apart: two reference frames 0.4 s apart score
  // below it, most of the picture (floor, rail, panels) being the same.
  const SsimResult apart = Ssim(refs[3], refs[4]);
  std::printf("reference frames %ld and %ld: SSIM %.5f\n", picks[3], picks[4], apart.all);
  EXPECT_LT(apart.all, 0.97);
}

// Drawing only what changed gives the frame that drawing every pixel gives,
// arrows of a tip push and a cart push coming and going included.
TEST(RenderPicture, IncrementalFramesEqualFullFrames) {
  RunRecording rec = LoadRunRecording(kFixture);
  rec.disturbances.push_back({1.0, 1.05, true, 0.3, 1});
  rec.disturbances.push_back({2.0, 2.1, false, 0.0, -1});
  const int W = 640, H = 360;
  OffscreenContext ctx(W, H);
  SceneStyle full_style;
  full_style.incremental = false;
  SceneRenderer incremental(ctx, rec), full(ctx, rec, full_style);
  std::vector<std::uint8_t> a(static_cast<size_t>(W) * H * 4), b(a.size());
  long differing_frames = 0, frames = 0;
  int worst = 0;
  for (long i = 0; i < VideoFrameCount(rec, 30); ++i) {
    const double t = static_cast<double>(i) / 30.0;
    incremental.Draw(t);
    incremental.ReadFrame(a.data());
    if (i % 4 != 0) continue;  // every frame is drawn, every 4th compared
    full.Draw(t);
    full.ReadFrame(b.data());
    int d = 0;
    for (size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(int{a[k]} - int{b[k]}));
    worst = std::max(worst, d);
    differing_frames += d > 0;
    ++frames;
  }
  EXPECT_EQ(worst, 0) << differing_frames << " of " << frames << " frames differ";
  EXPECT_GE(frames, 25);
}

// Live GL objects of every kind the renderer makes, by asking GL about
// each name up to `names` (names count up from 1 in a fresh context).
int LiveGlObjects(GLuint names) {
  int live = 0;
  for (GLuint i = 1; i <= names; ++i) {
    live += glIsBuffer(i) + glIsVertexArray(i) + glIsTexture(i) + glIsFramebuffer(i) + glIsRenderbuffer(i) +
            glIsProgram(i) + glIsShader(i);
  }
  return live;
}

TEST(SceneRenderer, DeletesItsGlObjects) {
  const RunRecording rec = LoadRunRecording(kFixture);
  OffscreenContext ctx(320, 180);
  constexpr GLuint kNames = 256;
  ASSERT_EQ(LiveGlObjects(kNames), 0);
  for (int round = 0; round < 2; ++round) {
    {
      SceneRenderer scene(ctx, rec);
      scene.Draw(1.0);
      std::vector<std::uint8_t> frame(320 * 180 * 4);
      scene.ReadFrame(frame.data());
      // At least 4 vertex arrays and buffers, a texture, 3 framebuffers,
      // 5 renderbuffers and 2 programs (their shaders live on with them).
      EXPECT_GE(LiveGlObjects(kNames), 19) << "round " << round;
    }
    EXPECT_EQ(LiveGlObjects(kNames), 0) << "round " << round;
  }
}

}  // namespace
}  // namespace nmpc
