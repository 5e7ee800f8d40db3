#pragma once
// The picture of a run at one instant: rail with end stops and the soft-limit
// marks, cart, belt and pulleys, pendulum rod and tip, a floor, the NMPC's
// predicted horizon as translucent ghost poses, an arrow while a disturbance
// acts; over it text (FreeType) and strip charts of p, theta and u with their
// limits. It reads a RunRecording only -- never the controller.
//
// The camera looks straight along +y at the plane of the pendulum, so the
// picture of that plane is a similarity: angles in the image are the
// pendulum's angles (the video tests rely on it).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "render/gl_context.hpp"
#include "render/run_recording.hpp"

namespace nmpc {

struct SceneStyle {
  bool overlays = true;
  bool ghosts = true;
  int ghost_stride = 6;  // every 6th predicted sample (0.15 s apart)
  int samples = 4;       // multisampling: 4, or 1 for none
  // Draw again only what can have changed since the previous frame (the
  // moving parts, the numbers, the charts' new ends); false: every pixel of
  // every frame, as the picture is defined.
  bool incremental = true;
};

// Where one Draw's time goes (the profile of docs/video.md, "Speed"): each
// phase is finished (glFinish) before the next starts, so that llvmpipe's
// deferred rasterisation is charged to the phase that queued it. Seconds.
struct DrawTimes {
  double scene = 0;     // the static scene copied in, the moving parts and the ghosts
  double overlays = 0;  // text, panels and strip charts
  double resolve = 0;   // the multisample resolve into the frame
  double readback = 0;  // the frame into memory
};

// Colours that identify objects in the image (tests look for them).
struct SceneColours {
  static constexpr float kRod[3] = {1.0f, 0.45f, 0.05f};
  static constexpr float kCart[3] = {0.12f, 0.32f, 0.85f};
};

class SceneRenderer {
 public:
  // Needs a current OffscreenContext. Throws RenderError on GL failures.
  SceneRenderer(OffscreenContext& ctx, const RunRecording& rec, const SceneStyle& style = {});
  ~SceneRenderer();  // deletes its GL objects: `ctx` must still be current
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Renders the run at time t into the renderer's frame; with `times`,
  // finishes each phase before the next and adds its wall time there.
  void Draw(double t, DrawTimes* times = nullptr);
  // The frame last drawn: width x height RGBA pixels, 8 bit a channel, rows
  // bottom to top (OpenGL's order), into `rgba`.
  void ReadFrame(std::uint8_t* rgba, DrawTimes* times = nullptr);
  // Pixel of a world point (x right along the rail, y into the picture, z
  // up), origin at the top-left corner of the frame.
  Eigen::Vector2d Project(double x, double y, double z) const;
  static constexpr double kRodPlaneY = -0.04;  // the pendulum swings in this plane
  static constexpr double kPivotZ = 0.0;

 private:
  struct Gl;
  // Pixels, origin at the top-left corner, x1 and y1 excluded.
  struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };
  static Rect Union(const Rect& a, const Rect& b);
  Rect Clamp(double x0, double y0, double x1, double y1) const;  // grown by the edges' reach, within the frame
  void DrawStaticScene();
  // Draws the moving parts of the 3D scene (with draw = false, only finds
  // them); returns the rectangle they lie in.
  Rect DrawDynamicScene(const RecordedState& st, double t, bool draw);
  // Queues the text and charts for drawing, and adds to `changed` where they
  // differ from the previous frame's.
  void BuildOverlays(const RecordedState& st, double t, std::vector<Rect>& changed);

  std::unique_ptr<Gl> gl_;
  OffscreenContext& ctx_;
  const RunRecording& rec_;
  SceneStyle style_;
  Eigen::Matrix4f view_proj_;
  bool static_drawn_ = false;
  bool have_last_ = false;  // a frame was drawn: last_* describe it
  double last_t_ = 0.0, last_sample_t_ = 0.0;
  Rect last_scene_;
  std::vector<Rect> rects_;  // to draw this frame
};

}  // namespace nmpc
