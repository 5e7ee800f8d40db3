#include "render/scene_renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <numbers>
#include <algorithm>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "plant/angle.hpp"
#include "render/text_atlas.hpp"

namespace nmpc {
namespace {

using Eigen::Matrix3f;
using Eigen::Matrix4f;
using Eigen::Vector3f;

float F(int v) { return static_cast<float>(v); }

// Adds the time since the last mark to `*slot` once the GL work queued so
// far is done; nothing without a DrawTimes to fill.
class PhaseClock {
 public:
  explicit PhaseClock(DrawTimes* times) : times_(times), last_(std::chrono::steady_clock::now()) {}
  void Mark(double DrawTimes::*slot) {
    if (!times_) return;
    glFinish();
    const auto now = std::chrono::steady_clock::now();
    times_->*slot += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  DrawTimes* times_;
  std::chrono::steady_clock::time_point last_;
};

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
uniform mat4 view_proj;
uniform mat4 model;
uniform mat3 normal_mat;
out vec3 n_w;
void main() {
  n_w = normal_mat * nrm;
  gl_Position = view_proj * model * vec4(pos, 1.0);
})";

// Soft shading: a key light, a sky/ground hemisphere term and ambient.
const char* kMeshFs = R"(#version 330 core
in vec3 n_w;
uniform vec4 colour;
out vec4 frag;
void main() {
  vec3 n = normalize(n_w);
  vec3 l = normalize(vec3(-0.35, -0.8, 0.55));
  float diff = max(dot(n, l), 0.0);
  float hemi = 0.5 + 0.5 * n.z;
  frag = vec4(colour.rgb * (0.32 + 0.22 * hemi + 0.52 * diff), colour.a);
})";

const char* kFlatVs = R"(#version 330 core
layout(location = 0) in vec2 pix;
layout(location = 1) in vec2 uv;
layout(location = 2) in vec4 rgba;
uniform vec2 viewport;
out vec2 v_uv;
out vec4 v_rgba;
void main() {
  v_uv = uv;
  v_rgba = rgba;
  gl_Position = vec4(2.0 * pix.x / viewport.x - 1.0, 1.0 - 2.0 * pix.y / viewport.y, 0.0, 1.0);
})";

// uv.x < 0 marks untextured geometry; text samples the glyph atlas.
const char* kFlatFs = R"(#version 330 core
in vec2 v_uv;
in vec4 v_rgba;
uniform sampler2D atlas;
out vec4 frag;
void main() {
  float a = v_uv.x < 0.0 ? 1.0 : texture(atlas, v_uv).r;
  frag = vec4(v_rgba.rgb, v_rgba.a * a);
})";

GLuint Compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    glDeleteShader(s);
    throw RenderError(std::string("render: shader compilation failed: ") + log);
  }
  return s;
}

// A failure deletes what it made.
GLuint Link(const char* vs, const char* fs) {
  const GLuint a = Compile(GL_VERTEX_SHADER, vs);
  GLuint b = 0;
  try {
    b = Compile(GL_FRAGMENT_SHADER, fs);
  } catch (const RenderError&) {
    glDeleteShader(a);
    throw;
  }
  const GLuint p = glCreateProgram();
  glAttachShader(p, a);
  glAttachShader(p, b);
  glLinkProgram(p);
  glDeleteShader(a);  // flagged: they go with the program
  glDeleteShader(b);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    glDeleteProgram(p);
    throw RenderError("render: shader link failed");
  }
  return p;
}

struct Mesh {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
};

Mesh Upload(const std::vector<float>& v) {  // interleaved pos(3) normal(3)
  Mesh m;
  glGenVertexArrays(1, &m.vao);
  glGenBuffers(1, &m.vbo);
  glBindVertexArray(m.vao);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  m.count = static_cast<GLsizei>(v.size() / 6);
  return m;
}

std::vector<float> CubeVertices() {  // unit cube centred at the origin
  std::vector<float> v;
  const float n[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const auto& f : n) {
    const Vector3f nn(f[0], f[1], f[2]);
    const Vector3f a = std::abs(nn.x()) > 0.5f ? Vector3f(0, 1, 0) : Vector3f(1, 0, 0);
    const Vector3f t1 = nn.cross(a).normalized() * 0.5f, t2 = nn.cross(t1).normalized() * 0.5f;
    const Vector3f c = nn * 0.5f;
    const Vector3f q[4] = {c - t1 - t2, c + t1 - t2, c + t1 + t2, c - t1 + t2};
    for (int idx : {0, 1, 2, 0, 2, 3}) {
      v.insert(v.end(), {q[idx].x(), q[idx].y(), q[idx].z(), nn.x(), nn.y(), nn.z()});
    }
  }
  return v;
}

std::vector<float> CylinderVertices(int seg) {  // axis y, radius 0.5, height 1
  std::vector<float> v;
  for (int i = 0; i < seg; ++i) {
    const float a0 = 2.0f * std::numbers::pi_v<float> * F(i) / F(seg), a1 = 2.0f * std::numbers::pi_v<float> * F(i + 1) / F(seg);
    const float x0 = 0.5f * std::cos(a0), z0 = 0.5f * std::sin(a0), x1 = 0.5f * std::cos(a1), z1 = 0.5f * std::sin(a1);
    const float q[6][6] = {{x0, -0.5f, z0, x0 * 2, 0, z0 * 2}, {x1, -0.5f, z1, x1 * 2, 0, z1 * 2},
                           {x1, 0.5f, z1, x1 * 2, 0, z1 * 2},  {x0, -0.5f, z0, x0 * 2, 0, z0 * 2},
                           {x1, 0.5f, z1, x1 * 2, 0, z1 * 2},  {x0, 0.5f, z0, x0 * 2, 0, z0 * 2}};
    for (const auto& p : q) v.insert(v.end(), p, p + 6);
    for (float y : {-0.5f, 0.5f}) {
      const float ny = y < 0 ? -1.0f : 1.0f;
      v.insert(v.end(), {0, y, 0, 0, ny, 0, x0, y, z0, 0, ny, 0, x1, y, z1, 0, ny, 0});
    }
  }
  return v;
}

std::vector<float> SphereVertices(int rings, int seg) {  // radius 0.5
  std::vector<float> v;
  auto pt = [](float th, float ph) {
    return Vector3f(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  };
  for (int r = 0; r < rings; ++r) {
    const float t0 = std::numbers::pi_v<float> * F(r) / F(rings), t1 = std::numbers::pi_v<float> * F(r + 1) / F(rings);
    for (int s = 0; s < seg; ++s) {
      const float p0 = 2 * std::numbers::pi_v<float> * F(s) / F(seg), p1 = 2 * std::numbers::pi_v<float> * F(s + 1) / F(seg);
      const Vector3f q[4] = {pt(t0, p0), pt(t1, p0), pt(t1, p1), pt(t0, p1)};
      for (int idx : {0, 1, 2, 0, 2, 3}) {
        const Vector3f n = q[idx];
        const Vector3f p = 0.5f * n;
        v.insert(v.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()});
      }
    }
  }
  return v;
}

Matrix4f Perspective(float fovy_rad, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(fovy_rad / 2);
  Matrix4f m = Matrix4f::Zero();
  m(0, 0) = t / aspect;
  m(1, 1) = t;
  m(2, 2) = (f + n) / (n - f);
  m(2, 3) = 2 * f * n / (n - f);
  m(3, 2) = -1;
  return m;
}

Matrix4f LookAt(const Vector3f& eye, const Vector3f& at, const Vector3f& up) {
  const Vector3f f = (at - eye).normalized(), s = f.cross(up).normalized(), u = s.cross(f);
  Matrix4f m = Matrix4f::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Matrix4f Model(const Vector3f& centre, const Vector3f& scale, float angle_about_y = 0.0f) {
  Eigen::Affine3f a = Eigen::Affine3f::Identity();
  a.translate(centre);
  a.rotate(Eigen::AngleAxisf(angle_about_y, Vector3f::UnitY()));
  a.scale(scale);
  return a.matrix();
}

}  // namespace

struct SceneRenderer::Gl {
  GLuint mesh_prog = 0, flat_prog = 0;
  Mesh cube, cylinder, sphere;
  GLuint flat_vao = 0, flat_vbo = 0, atlas_tex = 0;
  GLuint fbo = 0, colour_rb = 0, depth_rb = 0;  // where the scene is drawn (multisampled)
  GLuint frame_fbo = 0, frame_rb = 0;           // the resolved frame, one sample a pixel
  GLuint static_fbo = 0, static_colour_rb = 0, static_depth_rb = 0;  // the scene that never moves
  GLint u_view_proj = -1, u_model = -1, u_normal = -1, u_colour = -1, u_viewport = -1;
  std::unique_ptr<TextAtlas> font;
  std::vector<float> flat;  // pix(2) uv(2) rgba(4)
  GLsizei flat_vertices = 0;  // in flat_vbo

  // Every object above, also after a constructor that threw half-way (GL
  // ignores the name 0), in the context that made them: it is current, as
  // the SceneRenderer needs. A program in use would only be flagged.
  ~Gl() {
    glUseProgram(0);
    glDeleteProgram(mesh_prog);
    glDeleteProgram(flat_prog);
    for (const Mesh* m : {&cube, &cylinder, &sphere}) {
      glDeleteVertexArrays(1, &m->vao);
      glDeleteBuffers(1, &m->vbo);
    }
    glDeleteVertexArrays(1, &flat_vao);
    glDeleteBuffers(1, &flat_vbo);
    glDeleteTextures(1, &atlas_tex);
    const GLuint framebuffers[] = {fbo, frame_fbo, static_fbo};
    glDeleteFramebuffers(3, framebuffers);
    const GLuint renderbuffers[] = {colour_rb, depth_rb, frame_rb, static_colour_rb, static_depth_rb};
    glDeleteRenderbuffers(5, renderbuffers);
  }

  void Draw(const Mesh& m, const Matrix4f& model, const float rgb[3], float alpha = 1.0f) {
    glUniformMatrix4fv(u_model, 1, GL_FALSE, model.data());
    const Matrix3f nm = model.block<3, 3>(0, 0).inverse().transpose();
    glUniformMatrix3fv(u_normal, 1, GL_FALSE, nm.data());
    glUniform4f(u_colour, rgb[0], rgb[1], rgb[2], alpha);
    glBindVertexArray(m.vao);
    glDrawArrays(GL_TRIANGLES, 0, m.count);
  }
  void Quad(float x0, float y0, float x1, float y1, const float c[4]) {
    const float v[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
    for (const auto& p : v) flat.insert(flat.end(), {p[0], p[1], -1, -1, c[0], c[1], c[2], c[3]});
  }
  void Line(float x0, float y0, float x1, float y1, float w, const float c[4]) {
    // A line as a thin quad: core-profile wide lines are not portable.
    const float dx = x1 - x0, dy = y1 - y0, len = std::max(std::hypot(dx, dy), 1e-6f);
    const float nx = -dy / len * w * 0.5f, ny = dx / len * w * 0.5f;
    const float v[6][2] = {{x0 + nx, y0 + ny}, {x1 + nx, y1 + ny}, {x1 - nx, y1 - ny},
                           {x0 + nx, y0 + ny}, {x1 - nx, y1 - ny}, {x0 - nx, y0 - ny}};
    for (const auto& p : v) flat.insert(flat.end(), {p[0], p[1], -1, -1, c[0], c[1], c[2], c[3]});
  }
  // Returns the pen's position after the last glyph.
  float Text(const TextAtlas& f, float x, float baseline, const std::u32string& s, const float c[4]) {
    for (char32_t ch : s) {
      const Glyph& g = f.glyph(ch);
      const float x0 = x + F(g.bearing_x), y0 = baseline - F(g.bearing_y);
      const float x1 = x0 + F(g.width), y1 = y0 + F(g.height);
      const float v[6][4] = {{x0, y0, g.u0, g.v0}, {x1, y0, g.u1, g.v0}, {x1, y1, g.u1, g.v1},
                             {x0, y0, g.u0, g.v0}, {x1, y1, g.u1, g.v1}, {x0, y1, g.u0, g.v1}};
      for (const auto& p : v) flat.insert(flat.end(), {p[0], p[1], p[2], p[3], c[0], c[1], c[2], c[3]});
      x += static_cast<float>(g.advance);
    }
    return x;
  }
};

SceneRenderer::SceneRenderer(OffscreenContext& ctx, const RunRecording& rec, const SceneStyle& style)
    : gl_(std::make_unique<Gl>()), ctx_(ctx), rec_(rec), style_(style) {
  Gl& g = *gl_;
  g.mesh_prog = Link(kMeshVs, kMeshFs);
  g.flat_prog = Link(kFlatVs, kFlatFs);
  g.u_view_proj = glGetUniformLocation(g.mesh_prog, "view_proj");
  g.u_model = glGetUniformLocation(g.mesh_prog, "model");
  g.u_normal = glGetUniformLocation(g.mesh_prog, "normal_mat");
  g.u_colour = glGetUniformLocation(g.mesh_prog, "colour");
  g.u_viewport = glGetUniformLocation(g.flat_prog, "viewport");
  g.cube = Upload(CubeVertices());
  g.cylinder = Upload(CylinderVertices(40));
  g.sphere = Upload(SphereVertices(16, 24));

  glGenVertexArrays(1, &g.flat_vao);
  glGenBuffers(1, &g.flat_vbo);
  glBindVertexArray(g.flat_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.flat_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(4 * sizeof(float)));

  const int h = ctx.height();
  g.font = std::make_unique<TextAtlas>(DefaultFontFile(), std::max(12, h / 32));
  glGenTextures(1, &g.atlas_tex);
  glBindTexture(GL_TEXTURE_2D, g.atlas_tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const TextAtlas& a = *g.font;
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, a.atlas_width(), a.atlas_height(), 0, GL_RED, GL_UNSIGNED_BYTE,
               a.bitmap().data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);

  // Multisampling in an off-screen framebuffer, resolved into the frame's.
  const GLsizei samples = style.samples > 1 ? style.samples : 0;
  glGenFramebuffers(1, &g.frame_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, g.frame_fbo);
  glGenRenderbuffers(1, &g.frame_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, g.frame_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, ctx.width(), ctx.height());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g.frame_rb);
  // The scene is drawn where it moves (fbo) over a copy of what never moves (static_fbo).
  for (GLuint* f : {&g.fbo, &g.static_fbo}) {
    GLuint* colour = f == &g.fbo ? &g.colour_rb : &g.static_colour_rb;
    GLuint* depth = f == &g.fbo ? &g.depth_rb : &g.static_depth_rb;
    glGenFramebuffers(1, f);
    glBindFramebuffer(GL_FRAMEBUFFER, *f);
    glGenRenderbuffers(1, colour);
    glBindRenderbuffer(GL_RENDERBUFFER, *colour);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, ctx.width(), ctx.height());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, *colour);
    glGenRenderbuffers(1, depth);
    glBindRenderbuffer(GL_RENDERBUFFER, *depth);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, ctx.width(), ctx.height());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, *depth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw RenderError(fmt::format("render: no {}-sample {}x{} framebuffer in this OpenGL", samples,
                                    ctx.width(), ctx.height()));
    }
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (glGetError() != GL_NO_ERROR) throw RenderError("render: OpenGL set-up failed");

  // Camera: straight along +y at the pendulum's plane, framing the rail.
  const float aspect = static_cast<float>(ctx.width()) / static_cast<float>(ctx.height());
  const float half_width = static_cast<float>(rec.end_stop_m) + 0.22f;
  const float fovy = 30.0f * std::numbers::pi_v<float> / 180.0f;
  const float dist = half_width / (std::tan(fovy / 2) * aspect);
  const float zc = 0.02f - 0.12f * static_cast<float>(rec.rod_length_m);  // room for the charts below
  view_proj_ = Perspective(fovy, aspect, 0.1f, 20.0f) *
               LookAt(Vector3f(0, static_cast<float>(kRodPlaneY) - dist, zc),
                      Vector3f(0, static_cast<float>(kRodPlaneY), zc), Vector3f(0, 0, 1));
}

SceneRenderer::~SceneRenderer() = default;

Eigen::Vector2d SceneRenderer::Project(double x, double y, double z) const {
  const Eigen::Vector4f c = view_proj_ * Eigen::Vector4f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z), 1.0f);
  const double nx = c.x() / c.w(), ny = c.y() / c.w();
  return {(nx + 1.0) / 2.0 * ctx_.width(), (1.0 - ny) / 2.0 * ctx_.height()};
}

namespace {

constexpr float kRailZ = -0.055f;
constexpr float kStopColour[3] = {0.12f, 0.12f, 0.13f};

// An axis-aligned box in the world that grows to hold points and their margins.
struct WorldBox {
  Vector3f lo = Vector3f::Constant(1e9f), hi = Vector3f::Constant(-1e9f);
  void Add(const Vector3f& c, const Vector3f& half) {
    lo = lo.cwiseMin(c - half);
    hi = hi.cwiseMax(c + half);
  }
};

}  // namespace

SceneRenderer::Rect SceneRenderer::Union(const Rect& a, const Rect& b) {
  if (a.x1 <= a.x0 || a.y1 <= a.y0) return b;
  if (b.x1 <= b.x0 || b.y1 <= b.y0) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

SceneRenderer::Rect SceneRenderer::Clamp(double x0, double y0, double x1, double y1) const {
  // Two pixels more on each side: multisampled edges and rounding.
  auto c = [](double v, int hi) { return std::clamp(static_cast<int>(std::floor(v)), 0, hi); };
  return {c(x0 - 2, ctx_.width()), c(y0 - 2, ctx_.height()), c(x1 + 3, ctx_.width()), c(y1 + 3, ctx_.height())};
}

void SceneRenderer::DrawStaticScene() {
  Gl& g = *gl_;
  const RunRecording& r = rec_;
  glBindFramebuffer(GL_FRAMEBUFFER, g.static_fbo);
  glClearColor(0.93f, 0.95f, 0.98f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glUseProgram(g.mesh_prog);
  glUniformMatrix4fv(g.u_view_proj, 1, GL_FALSE, view_proj_.data());
  const float stop = static_cast<float>(r.end_stop_m);
  const float rp = static_cast<float>(r.pulley_radius_m);
  const float rail_z = kRailZ;
  static constexpr float kFloor[3] = {0.80f, 0.81f, 0.83f}, kRail[3] = {0.36f, 0.37f, 0.40f},
                         kLimit[3] = {0.85f, 0.10f, 0.10f}, kPulley[3] = {0.70f, 0.72f, 0.76f},
                         kBelt[3] = {0.15f, 0.15f, 0.16f};
  // Floor, rail, end stops, soft-limit marks.
  g.Draw(g.cube, Model(Vector3f(0, 0.3f, -0.40f), Vector3f(6.0f, 2.0f, 0.02f)), kFloor);
  g.Draw(g.cube, Model(Vector3f(0, 0.03f, rail_z), Vector3f(2 * stop + 0.16f, 0.05f, 0.025f)), kRail);
  for (float s : {-1.0f, 1.0f}) {
    g.Draw(g.cube, Model(Vector3f(s * (stop + 0.02f), 0.0f, rail_z + 0.02f), Vector3f(0.03f, 0.08f, 0.09f)), kStopColour);
    g.Draw(g.cube, Model(Vector3f(s * static_cast<float>(r.p_max), -0.035f, rail_z + 0.02f),
                         Vector3f(0.008f, 0.01f, 0.075f)), kLimit);
    // Pulleys at the rail's ends (the motor's at -x) and the two belt runs.
    g.Draw(g.cylinder, Model(Vector3f(s * (stop + 0.08f), 0.02f, rail_z), Vector3f(2 * rp, 0.02f, 2 * rp)), kPulley);
  }
  for (float side : {-1.0f, 1.0f}) {
    g.Draw(g.cube, Model(Vector3f(0, 0.02f, rail_z + side * rp), Vector3f(2 * (stop + 0.08f), 0.012f, 0.004f)), kBelt);
  }
}

SceneRenderer::Rect SceneRenderer::DrawDynamicScene(const RecordedState& st, double t, bool draw) {
  Gl& g = *gl_;
  const RunRecording& r = rec_;
  const float L = static_cast<float>(r.rod_length_m);
  const float p = static_cast<float>(st.p);
  static constexpr float kTip[3] = {0.55f, 0.05f, 0.08f}, kGhost[3] = {0.62f, 0.70f, 0.95f},
                         kArrow[3] = {0.10f, 0.65f, 0.20f};
  // What is drawn lies in `box`: each part's centre with a margin of at
  // least its half-extent in every direction.
  WorldBox box;
  const Vector3f part(0.03f, 0.03f, 0.03f);
  if (draw) {
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glUseProgram(g.mesh_prog);
    glUniformMatrix4fv(g.u_view_proj, 1, GL_FALSE, view_proj_.data());
  }
  // Cart, pendulum rod and tip.
  const Vector3f cart(p, 0.0f, -0.02f);
  box.Add(cart, Vector3f(0.065f, 0.04f, 0.03f));
  if (draw) g.Draw(g.cube, Model(cart, Vector3f(0.12f, 0.07f, 0.05f)), SceneColours::kCart);
  const float th = static_cast<float>(st.theta);
  const float rod_y = static_cast<float>(kRodPlaneY);
  const Vector3f tip(p - L * std::sin(th), rod_y, L * std::cos(th));
  const Vector3f pivot(p, rod_y, static_cast<float>(kPivotZ));
  box.Add(tip, part);
  box.Add(pivot, part);
  if (draw) {
    g.Draw(g.cube, Model(0.5f * (pivot + tip), Vector3f(0.014f, 0.014f, L), -th), SceneColours::kRod);
    g.Draw(g.sphere, Model(tip, Vector3f(0.04f, 0.04f, 0.04f)), kTip);
    g.Draw(g.cylinder, Model(pivot + Vector3f(0, -0.012f, 0), Vector3f(0.022f, 0.012f, 0.022f)), kStopColour);
  }

  // Disturbance arrow, pointing where the force pushes.
  for (const DisturbanceWindow& d : r.disturbances) {
    if (t < d.start_s || t >= d.end_s + 0.15) continue;  // held a little so that it is seen
    const Vector3f at = d.at_tip ? tip : Vector3f(p, 0.0f, -0.02f);
    const Vector3f dir = d.at_tip ? Vector3f(std::cos(static_cast<float>(d.angle_rad)), 0.0f,
                                             std::sin(static_cast<float>(d.angle_rad)))
                                  : Vector3f(static_cast<float>(d.sign), 0.0f, 0.0f);
    const float len = 0.16f;
    const Vector3f centre = at - dir * (0.5f * len + 0.04f) + Vector3f(0, -0.06f, 0);
    const float ang = std::atan2(dir.x(), dir.z());
    box.Add(centre, Vector3f::Constant(0.5f * len + 0.03f));
    box.Add(at + Vector3f(0, -0.06f, 0), part);
    if (draw) {
      g.Draw(g.cube, Model(centre, Vector3f(0.012f, 0.012f, len), ang), kArrow);
      g.Draw(g.cube, Model(at - dir * 0.045f + Vector3f(0, -0.06f, 0), Vector3f(0.035f, 0.02f, 0.035f), ang), kArrow);
    }
  }

  // Ghost poses of the predicted horizon: translucent, after the opaque scene.
  if (style_.ghosts && st.last && !st.last->horizon_p.empty()) {
    if (draw) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
    }
    const auto& hp = st.last->horizon_p;
    const auto& ht = st.last->horizon_theta;
    for (size_t k = static_cast<size_t>(style_.ghost_stride); k < hp.size(); k += static_cast<size_t>(style_.ghost_stride)) {
      const float gp = static_cast<float>(hp[k]), gt = static_cast<float>(ht[k]);
      const Vector3f gtip(gp - L * std::sin(gt), rod_y + 0.01f, L * std::cos(gt));
      const Vector3f gpiv(gp, rod_y + 0.01f, 0.0f);
      box.Add(gtip, part);
      box.Add(gpiv, part);
      if (!draw) continue;
      const float alpha = 0.35f * (1.0f - 0.7f * static_cast<float>(k) / static_cast<float>(hp.size()));
      g.Draw(g.cube, Model(0.5f * (gpiv + gtip), Vector3f(0.010f, 0.010f, L), -gt), kGhost, alpha);
      g.Draw(g.sphere, Model(gtip, Vector3f(0.028f, 0.028f, 0.028f)), kGhost, alpha);
    }
    if (draw) glDepthMask(GL_TRUE);
  }

  // The box's picture: its corners' projections bound it (all lie in front of the camera).
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector2d q = Project(c & 1 ? box.hi.x() : box.lo.x(), c & 2 ? box.hi.y() : box.lo.y(),
                                      c & 4 ? box.hi.z() : box.lo.z());
    x0 = std::min(x0, q.x());
    y0 = std::min(y0, q.y());
    x1 = std::max(x1, q.x());
    y1 = std::max(y1, q.y());
  }
  return Clamp(x0, y0, x1, y1);
}

void SceneRenderer::BuildOverlays(const RecordedState& st, double t, std::vector<Rect>& changed) {
  Gl& g = *gl_;
  const RunRecording& r = rec_;
  const int W = ctx_.width(), H = ctx_.height();
  const TextAtlas& big = *g.font;
  static constexpr float kPanel[4] = {0.05f, 0.06f, 0.09f, 0.72f}, kWhite[4] = {1, 1, 1, 1},
                         kGrey[4] = {0.6f, 0.62f, 0.66f, 1}, kRed[4] = {0.95f, 0.25f, 0.25f, 0.9f},
                         kSig[3][4] = {{0.45f, 0.65f, 1.0f, 1}, {1.0f, 0.6f, 0.2f, 1}, {0.75f, 0.5f, 1.0f, 1}};
  const float lh = static_cast<float>(big.line_height());
  const float m = 0.015f * F(H);
  // Numbers, top left.
  const std::u32string lines[5] = {
      [&] { std::string s = fmt::format("t  {:6.3f} s", t); return std::u32string(s.begin(), s.end()); }(),
      [&] { std::string s = fmt::format("p  {:+6.3f} m", st.p); return std::u32string(s.begin(), s.end()); }(),
      [&] { std::string s = fmt::format("  {:+6.3f} rad", WrapAngle(st.theta)); std::u32string u(s.begin(), s.end()); return U"\u03b8" + u; }(),
      [&] { std::string s = fmt::format("u  {:+6.3f}", st.u); return std::u32string(s.begin(), s.end()); }(),
      [&] { std::string s = fmt::format("solve {:5.2f} ms  {} SQP", st.solve_ms, st.sqp_iterations); return std::u32string(s.begin(), s.end()); }(),
  };
  g.Quad(m, m, m + 15.5f * lh, m + 5.4f * lh, kPanel);
  float text_x1 = m + 15.5f * lh;
  for (int i = 0; i < 5; ++i) {
    text_x1 = std::max(text_x1, g.Text(big, m + 0.5f * lh, m + (1.1f + static_cast<float>(i)) * lh, lines[i], kWhite));
  }
  // The numbers change every frame: their panel, and any glyph beyond it.
  changed.push_back(Clamp(0, 0, text_x1 + lh, m + 6.5f * lh));
  {
    const std::string n = r.name;
    g.Text(big, static_cast<float>(W) - m - static_cast<float>(n.size()) * 0.62f * lh, m + lh, std::u32string(n.begin(), n.end()), kGrey);
  }
  // Strip charts of p, theta, u over the whole run, with limits.
  const double T = std::max(r.duration_s(), 1e-6);
  const float ch = 0.2f * F(H), cw = (static_cast<float>(W) - 4 * m) / 3.0f, cy0 = static_cast<float>(H) - m - ch;
  const double ranges[3] = {r.end_stop_m, std::numbers::pi, std::max(r.u_max * 1.4, 0.1)};
  const double limits[3] = {r.p_max, 0.0, r.u_max};
  const char32_t* labels[3] = {U"p [m]", U"\u03b8 [rad]", U"u [PWM]"};
  for (int c = 0; c < 3; ++c) {
    const float x0 = m + static_cast<float>(c) * (cw + m), x1 = x0 + cw;
    g.Quad(x0, cy0, x1, cy0 + ch, kPanel);
    auto Y = [&](double v) { return cy0 + ch * 0.5f - static_cast<float>(v / ranges[c]) * ch * 0.45f; };
    auto X = [&](double tt) { return x0 + static_cast<float>(tt / T) * cw; };
    g.Line(x0, Y(0), x1, Y(0), 1.0f, kGrey);
    if (limits[c] > 0) {
      g.Line(x0, Y(limits[c]), x1, Y(limits[c]), 1.5f, kRed);
      g.Line(x0, Y(-limits[c]), x1, Y(-limits[c]), 1.5f, kRed);
    }
    double prev_t = 0, prev_v = 0;
    bool first = true;
    for (const RecordedSample& s : r.samples) {
      if (s.t > t) break;
      const double v = c == 0 ? s.p : c == 1 ? WrapAngle(s.theta) : s.u;
      if (!first && std::abs(v - prev_v) < 0.9 * ranges[c]) g.Line(X(prev_t), Y(prev_v), X(s.t), Y(v), 2.0f, kSig[c]);
      prev_t = s.t;
      prev_v = v;
      first = false;
    }
    g.Line(X(t), cy0, X(t), cy0 + ch, 1.0f, kGrey);
    g.Text(big, x0 + 0.02f * cw, cy0 + 1.0f * lh, labels[c], kWhite);
    // What changed since the previous frame: the cursor moved from X(last_t_)
    // and the trace grew from the last sample before it (the segment that
    // starts there is new), up to X(t).
    changed.push_back(Clamp(X(std::min(last_t_, last_sample_t_)), cy0, X(t), cy0 + ch));
  }
  glBindVertexArray(g.flat_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.flat_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.flat.size() * sizeof(float)), g.flat.data(), GL_STREAM_DRAW);
  g.flat_vertices = static_cast<GLsizei>(g.flat.size() / 8);
  g.flat.clear();
}

void SceneRenderer::Draw(double t, DrawTimes* times) {
  Gl& g = *gl_;
  PhaseClock clock(times);
  const RecordedState st = StateAt(rec_, t);
  const int W = ctx_.width(), H = ctx_.height();
  glViewport(0, 0, W, H);
  if (!static_drawn_) {
    DrawStaticScene();
    static_drawn_ = true;
  }
  // Only where the picture can differ from the previous frame's is it drawn
  // again: the moving parts' box now and before, the numbers, the charts'
  // new ends. Anything else (the first frame, time going back) redraws all.
  const bool all = !style_.incremental || !have_last_ || t < last_t_;
  rects_.clear();
  if (style_.overlays) BuildOverlays(st, t, rects_);
  const Rect scene_now = DrawDynamicScene(st, t, false);
  if (all) {
    rects_.assign(1, Rect{0, 0, W, H});
  } else {
    rects_.push_back(Union(scene_now, last_scene_));
  }

  glEnable(GL_SCISSOR_TEST);
  for (const Rect& q : rects_) {
    if (q.x1 <= q.x0 || q.y1 <= q.y0) continue;
    const GLint x0 = q.x0, y0 = H - q.y1, x1 = q.x1, y1 = H - q.y0;  // OpenGL's rows count from the bottom
    glScissor(x0, y0, x1 - x0, y1 - y0);
    // The scene that never moves, as drawn once (its samples and depths).
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g.static_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g.fbo);
    glBlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, g.fbo);
    DrawDynamicScene(st, t, true);
    clock.Mark(&DrawTimes::scene);
    if (style_.overlays) {
      glDisable(GL_DEPTH_TEST);
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glUseProgram(g.flat_prog);
      glUniform2f(g.u_viewport, static_cast<float>(W), static_cast<float>(H));
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, g.atlas_tex);
      glBindVertexArray(g.flat_vao);
      glDrawArrays(GL_TRIANGLES, 0, g.flat_vertices);
    }
    clock.Mark(&DrawTimes::overlays);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g.fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g.frame_fbo);
    glBlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    clock.Mark(&DrawTimes::resolve);
  }
  glDisable(GL_SCISSOR_TEST);
  have_last_ = true;
  last_t_ = t;
  last_sample_t_ = st.last ? st.last->t : t;
  last_scene_ = scene_now;
}

void SceneRenderer::ReadFrame(std::uint8_t* rgba, DrawTimes* times) {
  PhaseClock clock(times);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl_->frame_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, ctx_.width(), ctx_.height(), GL_RGBA, GL_UNSIGNED_BYTE, rgba);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  clock.Mark(&DrawTimes::readback);
}

}  // namespace nmpc
