// The video against the run it shows: decoded independently, the stream is
// H.264/yuv420p at the asked size, frame count and duration; in chosen
// frames the pendulum's angle and the cart's position, found by their
// colours, match the log. And failures leave no file behind.

#include "render/render_video.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "render/gl_context.hpp"
#include "render/scene_renderer.hpp"
#include "src/run_scenario.hpp"
#include "tests/render/video_probe.hpp"

namespace nmpc {
namespace {

namespace fs = std::filesystem;

// One simulated run shared by the tests: the swing-up, 4 s.
const std::string& RunDir() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/render_test_run";
    Scenario sc = LoadScenario("scenarios/swing_up.yaml");
    sc.duration_s = 4.0;
    RunExtras extras;
    extras.figures = false;
    RunScenario(sc, d, {}, extras);
    return d;
  }();
  return dir;
}

RenderVideoOptions Small() {
  RenderVideoOptions o;
  o.video.width = 640;
  o.video.height = 360;
  o.video.fps = 25;
  return o;
}

TEST(RenderVideo, WritesH264Yuv420pWithTheRightFramesAndDuration) {
  const RunRecording rec = LoadRunRecording(RunDir());
  const std::string out = ::testing::TempDir() + "/render_test.mp4";
  fs::remove(out);
  RenderVideo(rec, out, Small());
  const VideoProbe v = ProbeVideo(out);
  ASSERT_TRUE(v.opened);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.pixel_format, "yuv420p");
  EXPECT_EQ(v.width, 640);
  EXPECT_EQ(v.height, 360);
  EXPECT_NEAR(v.fps, 25.0, 1e-9);
  const double duration = rec.duration_s();
  EXPECT_NEAR(static_cast<double>(v.decoded_frames), duration * 25.0, 1.0);
  EXPECT_NEAR(v.duration_s, duration, 1.5 / 25.0);
  EXPECT_TRUE(v.index_before_data) << "moov must precede mdat (faststart)";
  EXPECT_FALSE(fs::exists(out + ".part.mp4"));
}

// Pixels of a colour family: the hue of `rgb` at any brightness.
bool Like(const std::uint8_t* px, const float rgb[3]) {
  const float r = px[0], g = px[1], b = px[2];
  const float m = std::max({r, g, b});
  if (m < 60.0f) return false;
  const float cm = std::max({rgb[0], rgb[1], rgb[2]});
  return std::abs(r / m - rgb[0] / cm) < 0.16f && std::abs(g / m - rgb[1] / cm) < 0.16f &&
         std::abs(b / m - rgb[2] / cm) < 0.16f;
}

TEST(RenderVideo, PictureShowsThePendulumAngleAndTheCartPosition) {
  const RunRecording rec = LoadRunRecording(RunDir());
  RenderVideoOptions o = Small();
  o.video.width = 960;
  o.video.height = 540;
  const std::string out = ::testing::TempDir() + "/render_pose_test.mp4";
  RenderVideo(rec, out, o);
  std::vector<long> picks;
  for (long i = 5; i < VideoFrameCount(rec, o.video.fps); i += 7) picks.push_back(i);
  const VideoProbe v = ProbeVideo(out, picks);
  ASSERT_EQ(v.frames.size(), picks.size());

  // The same camera as the video's, for the expected pixels.
  OffscreenContext ctx(o.video.width, o.video.height);
  SceneRenderer scene(ctx, rec);
  int checked = 0;
  for (const auto& [index, img] : v.frames) {
    const double t = static_cast<double>(index) / o.video.fps;
    const RecordedState s = StateAt(rec, t);
    const Eigen::Vector2d pivot = scene.Project(s.p, SceneRenderer::kRodPlaneY, SceneRenderer::kPivotZ);
    const double px_per_m = (scene.Project(s.p + 0.1, SceneRenderer::kRodPlaneY, 0).x() - pivot.x()) / 0.1;
    const double reach = rec.rod_length_m * px_per_m;
    // Skip frames whose rod would run under the text panel (top left).
    const Eigen::Vector2d tip = pivot + reach * Eigen::Vector2d(-std::sin(s.theta), -std::cos(s.theta));
    if (tip.x() < 0.32 * img.width && tip.y() < 0.25 * img.height) continue;
    // Rod pixels within reach of the pivot; cart pixels in the cart's band.
    double sx = 0, sy = 0, n = 0;
    int cart_min = img.width, cart_max = -1;
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < img.width; ++x) {
        const std::uint8_t* px = img.at(x, y);
        const double dx = x + 0.5 - pivot.x(), dy = y + 0.5 - pivot.y();
        if (dx * dx + dy * dy < 1.1 * reach * 1.1 * reach && Like(px, SceneColours::kRod)) {
          sx += dx; sy += dy; n += 1;
        }
        if (y > pivot.y() + 0.01 * px_per_m && y < pivot.y() + 0.04 * px_per_m && Like(px, SceneColours::kCart)) {
          cart_min = std::min(cart_min, x);
          cart_max = std::max(cart_max, x);
        }
      }
    }
    ASSERT_GT(n, 20) << "no rod in frame " << index;
    ASSERT_GT(cart_max, cart_min) << "no cart in frame " << index;
    // Where the logged pose puts the rod's visible face: its centroid, seen
    // from the (projected) pivot, gives the angle.
    const double face_y = SceneRenderer::kRodPlaneY - 0.007;
    const double L = rec.rod_length_m;
    const Eigen::Vector2d piv_face = scene.Project(s.p, face_y, 0.0);
    const Eigen::Vector2d mid_face = scene.Project(s.p - 0.5 * L * std::sin(s.theta), face_y, 0.5 * L * std::cos(s.theta));
    const Eigen::Vector2d d_expected = mid_face - piv_face;
    const double dx_seen = sx / n + pivot.x() - piv_face.x(), dy_seen = sy / n + pivot.y() - piv_face.y();
    // Angle of the direction in the image, as theta is measured (0 up, positive towards -x).
    const double seen = std::atan2(-dx_seen, -dy_seen);
    const double expected = std::atan2(-d_expected.x(), -d_expected.y());
    const double err = std::remainder(seen - expected, 2 * std::numbers::pi);
    EXPECT_LT(std::abs(err), 3.0 * std::numbers::pi / 180.0)
        << "frame " << index << " t " << t << ": seen " << seen << " logged " << s.theta;
    EXPECT_LT(std::abs(std::remainder(expected - s.theta, 2 * std::numbers::pi)), 0.5 * std::numbers::pi / 180.0)
        << "the camera is not looking straight at the pendulum's plane";
    // The cart's silhouette: the projected extremes of its box.
    double lo = 1e9, hi = -1e9;
    for (double ex : {-0.06, 0.06})
      for (double ey : {-0.035, 0.035}) {
        const double u = scene.Project(s.p + ex, ey, -0.02).x();
        lo = std::min(lo, u);
        hi = std::max(hi, u);
      }
    const double centre_seen = 0.5 * (cart_min + cart_max + 1), centre_expected = 0.5 * (lo + hi);
    EXPECT_NEAR((centre_seen - centre_expected) / px_per_m, 0.0, 0.005) << "frame " << index << " p " << s.p;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST(RenderVideo, NoGlContextFailsClearlyAndWritesNothing) {
  const RunRecording rec = LoadRunRecording(RunDir());
  RenderVideoOptions o = Small();
  o.gl_major = 9;  // no such OpenGL
  const std::string out = ::testing::TempDir() + "/render_nogl.mp4";
  fs::remove(out);
  try {
    RenderVideo(rec, out, o);
    FAIL() << "rendered without a context";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("no OpenGL 9.5 core context"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".part.mp4"));
}

TEST(RenderVideo, NoEncoderFailsClearlyAndWritesNothing) {
  const RunRecording rec = LoadRunRecording(RunDir());
  RenderVideoOptions o = Small();
  o.video.codec = "no_such_encoder";
  const std::string out = ::testing::TempDir() + "/render_noenc.mp4";
  fs::remove(out);
  try {
    RenderVideo(rec, out, o);
    FAIL() << "rendered without an encoder";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("no encoder 'no_such_encoder'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".part.mp4"));
}

TEST(RunRecording, InterpolatesBetweenSamples) {
  RunRecording r;
  r.samples.resize(2);
  r.samples[0].t = 0.0;
  r.samples[0].theta = 1.0;
  r.samples[1].t = 0.025;
  r.samples[1].theta = 2.0;
  r.samples[0].u = 0.3;
  const RecordedState s = StateAt(r, 0.01);
  EXPECT_NEAR(s.theta, 1.4, 1e-12);
  EXPECT_DOUBLE_EQ(s.u, 0.3);  // the PWM is held, not interpolated
}

}  // namespace
}  // namespace nmpc

namespace nmpc {
namespace {

TEST(RenderVideo, RendersAMinimalLogSuchAsARigRecords) {
  // Only the columns the renderer needs, no scenario, parameters or horizons.
  const std::string dir = ::testing::TempDir() + "/render_rig_log";
  std::filesystem::create_directories(dir);
  {
    std::ofstream log(dir + "/log.csv");
    log << "t,p,theta,u_applied,sqp_iterations\n";
    for (int k = 0; k < 40; ++k) log << 0.025 * k << "," << 0.01 * k << "," << 0.05 * k << ",0.1,4\n";
  }
  const RunRecording rec = LoadRunRecording(dir);
  EXPECT_EQ(rec.samples.size(), 40u);
  EXPECT_TRUE(rec.samples.front().horizon_p.empty());
  RenderVideoOptions o;
  o.video.width = 320;
  o.video.height = 180;
  o.video.fps = 20;
  const std::string out = dir + "/video.mp4";
  RenderVideo(rec, out, o);
  const VideoProbe v = ProbeVideo(out);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_NEAR(static_cast<double>(v.decoded_frames), 1.0 * 20, 1.0);
}

TEST(RunRecording, MalformedLogNamesFileAndLine) {
  const std::string dir = ::testing::TempDir() + "/render_bad_log";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/log.csv") << "t,p,theta,u_applied,sqp_iterations\n0,0,0,0,1\n0.025,zero,0,0,1\n";
  try {
    LoadRunRecording(dir);
    FAIL() << "accepted a malformed log";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("log.csv:3: 'zero' is not a number"), std::string::npos) << e.what();
  }
}

// What the run-folder fuzzer found (tests/fuzz/run_folder_fuzz.cpp): an
// iteration count beyond int (a float-to-int conversion out of range,
// undefined), and times, states or PWM that are not finite or that span
// more than a double holds, which a video cannot be drawn from.
TEST(RunRecording, NumbersTheRendererCannotUseAreRefusedWithFileAndLine) {
  const std::string dir = ::testing::TempDir() + "/render_bad_numbers";
  std::filesystem::create_directories(dir);
  const std::string header = "t,p,theta,u_applied,sqp_iterations\n";
  const struct {
    const char* rows;
    const char* message;
  } cases[] = {
      {"0,0,0,0,1e300\n0.025,0,0,0,1\n", "log.csv:2: '1e300' is not a count"},
      {"0,0,0,0,1\n0.025,0,0,0,-1\n", "log.csv:3: '-1' is not a count"},
      {"0,0,0,0,1\ninf,0,0,0,1\n", "log.csv:3: 'inf' is not a finite number"},
      {"0,nan,0,0,1\n0.025,0,0,0,1\n", "log.csv:2: 'nan' is not a finite number"},
      {"0,0,0,-inf,1\n0.025,0,0,0,1\n", "log.csv:2: '-inf' is not a finite number"},
      {"-1e308,0,0,0,1\n1e308,0,0,0,1\n", "log.csv: the times span more than a double can hold"},
  };
  for (const auto& c : cases) {
    std::ofstream(dir + "/log.csv") << header << c.rows;
    try {
      LoadRunRecording(dir);
      ADD_FAILURE() << "accepted " << c.rows;
    } catch (const RenderError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
}

// The renderer's disturbance windows from a run folder's scenario.yaml: a
// tip push's angle from direction_deg, a cart push's sign from 'towards'
// (or, as the scenario accepts it, from direction_deg's cosine).
TEST(RunRecording, DisturbancesTakeTheirDirectionFromTheScenario) {
  const std::string dir = ::testing::TempDir() + "/render_disturbances";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/log.csv") << "t,p,theta,u_applied,sqp_iterations\n0,0,0,0,1\n0.025,0,0,0,1\n";
  std::ofstream(dir + "/scenario.yaml")
      << "events:\n"
         "  - {type: tip_impulse, t_s: 1, force_N: 1, duration_s: 0.05, direction_deg: 90}\n"
         "  - {type: cart_push, t_s: 2, force_N: 1, duration_s: 0.1, towards: -x}\n"
         "  - {type: cart_push, t_s: 3, force_N: 1, duration_s: 0.1, towards: +x}\n"
         "  - {type: cart_push, t_s: 4, force_N: 1, duration_s: 0.1, direction_deg: 180}\n"
         "  - {type: set_point, t_s: 5, p_m: 0.1}\n";
  const RunRecording rec = LoadRunRecording(dir);
  ASSERT_EQ(rec.disturbances.size(), 4u);
  EXPECT_TRUE(rec.disturbances[0].at_tip);
  EXPECT_DOUBLE_EQ(rec.disturbances[0].angle_rad, 0.5 * std::numbers::pi);
  EXPECT_DOUBLE_EQ(rec.disturbances[0].end_s, 1.05);
  EXPECT_FALSE(rec.disturbances[1].at_tip);
  EXPECT_EQ(rec.disturbances[1].sign, -1);
  EXPECT_EQ(rec.disturbances[2].sign, 1);
  EXPECT_EQ(rec.disturbances[3].sign, -1);
}

}  // namespace
}  // namespace nmpc
