// The OSMesa renderer. One frame:
//   1. per item: model matrix (X_WG with the scale in the geometry frame), MVP, normal matrix and a
//      bounding sphere, into a reused array (no allocation once the arrays have grown);
//   2. shadow pass (options.shadows): depth of the casters into (at most) a shadow_map_size² depth
//      texture, seen by an orthographic light camera fitted to the casters' bounding spheres, one
//      texel per pixel footprint at the nearest caster;
//   3. main pass into the (multisampled) FBO: opaque items, the checker ground, then transparent
//      items back to front with blending, each skipped when its bounding sphere is outside the
//      view frustum; Blinn–Phong per pixel (render/shading.hpp), one bilinear depth-compare
//      lookup per pixel on the shadow map (2×2 PCF);
//   4. MSAA resolve by a blit into a single-sampled FBO, which read() reads back and flips.
// Shaders are compiled, unit meshes built and FBOs allocated once, in the constructor; file
// meshes are uploaded once per renderer (parsed once per process, render/mesh_cache.hpp).
#include "render/renderer.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "render/gl_context.hpp"
#include "render/mesh_cache.hpp"
#include "render/shading.hpp"

namespace loopsim::render {

namespace {

using Mat4d = Eigen::Matrix4d;
using Mat4f = Eigen::Matrix4f;
using Mat3f = Eigen::Matrix3f;

// ---------------------------------------------------------------------------------------------
// Shaders (GLSL 3.30 core)

// The lit program comes in variants, chosen per draw: GROUND (checker, no specular, fog) or a
// body colour, and SHADOWS (one shadow-map lookup) or none. llvmpipe executes both sides of a
// branch under a mask, so features are compiled in or out rather than switched by uniforms.
const char* const kLitVertex = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_mvp;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
out vec3 v_world;
out vec3 v_normal;
#if SHADOWS
uniform mat4 u_shadow_matrix;   // world -> shadow-map texture coordinates and depth in [0, 1]
uniform float u_normal_offset;  // m: receivers are looked up slightly off their surface
out vec3 v_shadow;
#endif
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  vec3 n = normalize(u_normal_matrix * a_normal);
  v_world = world.xyz;
  v_normal = n;
#if SHADOWS
  v_shadow = (u_shadow_matrix * vec4(world.xyz + u_normal_offset * n, 1.0)).xyz;
#endif
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

const char* const kLitFragment = R"(
in vec3 v_world;
in vec3 v_normal;
uniform vec4 u_color;
uniform vec3 u_eye;
uniform vec3 u_to_light;        // unit, world
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_specular;
uniform float u_shininess;
out vec4 o_color;

#if SHADOWS
in vec3 v_shadow;
uniform sampler2DShadow u_shadow_map;  // bilinear compare: 2x2 PCF; border depth 1 = lit
#endif

#if GROUND
uniform vec3 u_ground_u;        // in-plane axes of the ground, divided by the tile size
uniform vec3 u_ground_v;
uniform vec3 u_checker_a;
uniform vec3 u_checker_b;
uniform vec3 u_fog_color;
uniform float u_fog_start;
uniform float u_fog_end;

// Integral from 0 to x of the square wave of period 2 that is +1 on [0, 1) and -1 on [1, 2).
float square_integral(float x) { return 1.0 - abs(1.0 - mod(x, 2.0)); }

// The square wave box-filtered over the pixel's footprint w (no aliasing towards the horizon).
float filtered_square(float x, float w) {
  return clamp((square_integral(x + 0.5 * w) - square_integral(x - 0.5 * w)) / w, -1.0, 1.0);
}
#endif

void main() {
#if GROUND
  vec2 p = vec2(dot(v_world, u_ground_u), dot(v_world, u_ground_v));
  vec2 w = max(fwidth(p), vec2(1e-3));
  vec3 base = mix(u_checker_b, u_checker_a, 0.5 + 0.5 * filtered_square(p.x, w.x) * filtered_square(p.y, w.y));
#else
  vec3 base = u_color.rgb;
#endif
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  float ndl = max(dot(n, u_to_light), 0.0);
#if SHADOWS
  float vis = textureLod(u_shadow_map, vec3(v_shadow.xy, min(v_shadow.z, 1.0)), 0.0);
#else
  float vis = 1.0;
#endif
#if GROUND
  vec3 color = base * (u_ambient + u_diffuse * ndl * vis);
  color = mix(color, u_fog_color, smoothstep(u_fog_start, u_fog_end, distance(v_world, u_eye)));
#else
  vec3 v = normalize(u_eye - v_world);
  float spec = ndl > 0.0 ? pow(max(dot(n, normalize(u_to_light + v)), 0.0), u_shininess) : 0.0;
  vec3 color = base * (u_ambient + u_diffuse * ndl * vis) + vec3(u_specular * spec * vis);
#endif
  o_color = vec4(clamp(color, 0.0, 1.0), u_color.a);
}
)";

const char* const kDepthVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_light_mvp;
void main() { gl_Position = u_light_mvp * vec4(a_position, 1.0); }
)";

const char* const kDepthFragment = R"(#version 330 core
void main() {}
)";

// ---------------------------------------------------------------------------------------------
// Geometry

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei index_count = 0;
  // Simplified versions in the same index buffer after the full one, each at most a quarter of the
  // one before (the first an eighth of the mesh), coarsest last (meshes only; none where
  // simplification did not pay): an index range and a bound on its deviation from the full mesh,
  // in mesh units.
  std::vector<MeshLevels::Level> levels;
  Vec3 center = Vec3::Zero();       // bounding box centre and half extents, mesh frame
  Vec3 half_extent = Vec3::Zero();
  bool closed = false;              // the unit primitives and closed meshes (closed_outward): back faces culled
};

// Interleaved position + normal, three indices per triangle.
struct MeshBuilder {
  std::vector<float> v;
  std::vector<std::uint32_t> i;

  std::uint32_t vertex(const Vec3& p, const Vec3& n) {
    v.insert(v.end(), {float(p.x()), float(p.y()), float(p.z()), float(n.x()), float(n.y()), float(n.z())});
    return static_cast<std::uint32_t>(v.size() / 6 - 1);
  }
  Vec3 pos(std::uint32_t k) const { return {v[6 * k], v[6 * k + 1], v[6 * k + 2]}; }
  Vec3 nrm(std::uint32_t k) const { return {v[6 * k + 3], v[6 * k + 4], v[6 * k + 5]}; }
  // Counter-clockwise seen from the side the vertex normals point to; degenerate ones are dropped.
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3 f = (pos(b) - pos(a)).cross(pos(c) - pos(a));
    if (f.squaredNorm() < 1e-20) return;
    if (f.dot(nrm(a) + nrm(b) + nrm(c)) < 0) std::swap(b, c);
    i.insert(i.end(), {a, b, c});
  }
};

MeshBuilder unit_box() {  // edges 1, centred
  MeshBuilder m;
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {-1.0, 1.0}) {
      Vec3 n = Vec3::Zero();
      n[axis] = sign;
      const Vec3 a = Vec3::Unit((axis + 1) % 3), b = Vec3::Unit((axis + 2) % 3);
      std::uint32_t k[4];
      int j = 0;
      for (double sa : {-0.5, 0.5})
        for (double sb : {-0.5, 0.5}) k[j++] = m.vertex(0.5 * n + sa * a + sb * b, n);
      m.triangle(k[0], k[1], k[3]);
      m.triangle(k[0], k[3], k[2]);
    }
  return m;
}

MeshBuilder unit_cylinder(int segments) {  // radius 0.5, length 1 along z, centred; with caps
  MeshBuilder m;
  const std::uint32_t side = static_cast<std::uint32_t>(m.v.size() / 6);
  for (int s = 0; s <= segments; ++s) {
    const double th = 2.0 * M_PI * s / segments;
    const Vec3 radial(std::cos(th), std::sin(th), 0.0);
    m.vertex(0.5 * radial - 0.5 * Vec3::UnitZ(), radial);
    m.vertex(0.5 * radial + 0.5 * Vec3::UnitZ(), radial);
  }
  for (int s = 0; s < segments; ++s) {
    const std::uint32_t b0 = side + 2 * s, t0 = b0 + 1, b1 = b0 + 2, t1 = b0 + 3;
    m.triangle(b0, b1, t1);
    m.triangle(b0, t1, t0);
  }
  for (double sign : {-1.0, 1.0}) {
    const Vec3 n = sign * Vec3::UnitZ();
    const std::uint32_t centre = m.vertex(0.5 * n, n);
    for (int s = 0; s <= segments; ++s) {
      const double th = 2.0 * M_PI * s / segments;
      m.vertex(Vec3(0.5 * std::cos(th), 0.5 * std::sin(th), 0.5 * sign), n);
    }
    for (int s = 0; s < segments; ++s) m.triangle(centre, centre + 1 + s, centre + 2 + s);
  }
  return m;
}

MeshBuilder unit_sphere(int slices, int stacks) {  // radius 0.5, UV
  MeshBuilder m;
  for (int st = 0; st <= stacks; ++st) {
    const double phi = M_PI * st / stacks;
    for (int sl = 0; sl <= slices; ++sl) {
      const double th = 2.0 * M_PI * sl / slices;
      const Vec3 n(std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th), std::cos(phi));
      m.vertex(0.5 * n, n);
    }
  }
  const auto at = [&](int st, int sl) { return static_cast<std::uint32_t>(st * (slices + 1) + sl); };
  for (int st = 0; st < stacks; ++st)
    for (int sl = 0; sl < slices; ++sl) {
      m.triangle(at(st, sl), at(st + 1, sl), at(st + 1, sl + 1));
      m.triangle(at(st, sl), at(st + 1, sl + 1), at(st, sl + 1));
    }
  return m;
}

MeshBuilder unit_quad() {  // [-1, 1]² in z = 0, normal +z
  MeshBuilder m;
  const std::uint32_t a = m.vertex({-1, -1, 0}, Vec3::UnitZ()), b = m.vertex({1, -1, 0}, Vec3::UnitZ()),
                      c = m.vertex({1, 1, 0}, Vec3::UnitZ()), d = m.vertex({-1, 1, 0}, Vec3::UnitZ());
  m.triangle(a, b, c);
  m.triangle(a, c, d);
  return m;
}

// ---------------------------------------------------------------------------------------------
// Matrices (computed in double, sent as float)

Mat4d look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 f = (target - eye).normalized();
  Vec3 s = f.cross(up);
  if (s.norm() < 1e-9 * std::max(1.0, up.norm())) s = f.cross(any_perpendicular(f));  // up ∥ view
  s.normalize();
  const Vec3 u = s.cross(f);
  Mat4d V = Mat4d::Identity();
  V.block<1, 3>(0, 0) = s.transpose();
  V.block<1, 3>(1, 0) = u.transpose();
  V.block<1, 3>(2, 0) = -f.transpose();
  V.block<3, 1>(0, 3) = -V.block<3, 3>(0, 0) * eye;
  return V;
}

Mat4d perspective(double fovy_rad, double aspect, double n, double f) {
  const double t = 1.0 / std::tan(0.5 * fovy_rad);
  Mat4d P = Mat4d::Zero();
  P(0, 0) = t / aspect;
  P(1, 1) = t;
  P(2, 2) = (f + n) / (n - f);
  P(2, 3) = 2.0 * f * n / (n - f);
  P(3, 2) = -1.0;
  return P;
}

// The model matrix of X_WG with the scale applied in the geometry frame.
Mat4d model_matrix(const Transform& X, const Vec3& s) {
  Mat4d M = Mat4d::Identity();
  M.block<3, 3>(0, 0) = X.R * s.asDiagonal();
  M.block<3, 1>(0, 3) = X.p;
  return M;
}

// A linked variant of the lit program and its uniform locations.
struct LitProgram {
  GLuint id = 0;
  GLint mvp = -1, model = -1, normal_matrix = -1, color = -1, eye = -1, to_light = -1, shadow_matrix = -1,
        normal_offset = -1, ground_u = -1, ground_v = -1, fog_start = -1, fog_end = -1;
};

std::string gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    default: {
      char b[16];
      std::snprintf(b, sizeof b, "0x%04x", e);
      return b;
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct Renderer::Impl {
  RenderOptions options;
  GlContext context;
  const GlFunctions& gl;
  int samples = 1;

  LitProgram lit[2][2];  // [ground][shadows], linked on first use
  GLuint depth_program = 0;
  GLint depth_light_mvp = -1;

  GpuMesh box, cylinder, sphere, quad;
  std::unordered_map<std::string, GpuMesh> meshes;  // by DrawItem::mesh_path as given

  GLuint ms_fbo = 0, ms_color = 0, ms_depth = 0;  // multisampled target (samples > 1)
  GLuint resolve_fbo = 0, resolve_color = 0, resolve_depth = 0;
  GLuint shadow_fbo = 0, shadow_texture = 0;
  int shadow_size = 0;

  // Per-frame work arrays, reused.
  struct Prepared {
    const GpuMesh* mesh;
    Mat4f model, mvp;
    Mat3f normal;
    Vec3 center;
    double radius, eye_distance;
    double scale;  // the largest of the item's scale factors (mesh units -> metres)
    std::array<float, 4> rgba;
    bool mirrored;  // negative scale determinant: the winding flips
    bool caster = false;  // drawn in the shadow pass: opaque enough, and its shadow can reach the view
  };
  std::vector<Prepared> prepared;
  std::vector<int> order;
  std::vector<std::uint8_t> scratch;  // GL's bottom-up rows
  Image image;
  Renderer::FrameStats stats;
  long* triangles = &stats.triangles;  // where draw_mesh counts: the pass being drawn

  explicit Impl(const RenderOptions& o) : options(o), context(o.gl_instance), gl(context.gl()) {}
  ~Impl();

  GLuint compile(GLenum type, const std::string& source, const char* what);
  GLuint link(const std::string& vs, const std::string& fs, const char* what);
  const LitProgram& program(bool ground, bool shadows);
  GpuMesh upload(const std::vector<float>& v, const MeshLevels& chain, bool closed);
  // A unit primitive at several resolutions, finest first; errors[l]: level l's largest deviation
  // from the exact shape, in mesh units.
  GpuMesh upload_primitive(const std::vector<MeshBuilder>& levels, const std::vector<double>& errors);
  void to_gpu(GpuMesh& m, const std::vector<float>& v, const std::vector<std::uint32_t>& idx);  // bounds, buffers
  void destroy(GpuMesh& m);
  void setup();
  void check_framebuffer(const char* what);
  void check_errors(const char* where);
  const GpuMesh& mesh_for(const DrawItem& item);
  // The full mesh, or the coarsest simplified version whose deviation (its error bound scaled to
  // world units) is below `invisible` (m).
  void draw_mesh(const GpuMesh& m, double scale = 1.0, double invisible = 0.0) {
    gl.BindVertexArray(m.vao);
    GLsizei first = 0, count = m.index_count;
    for (const MeshLevels::Level& l : m.levels)
      if (l.error * scale < invisible) first = static_cast<GLsizei>(l.first), count = static_cast<GLsizei>(l.count);
    *triangles += count / 3;
    gl.DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(std::size_t(first) * sizeof(std::uint32_t)));
  }
};

GLuint Renderer::Impl::compile(GLenum type, const std::string& source, const char* what) {
  const GLuint s = gl.CreateShader(type);
  const char* text = source.c_str();
  gl.ShaderSource(s, 1, &text, nullptr);
  gl.CompileShader(s);
  GLint ok = 0;
  gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
    gl.DeleteShader(s);
    throw RenderError(std::string("cannot compile the ") + what + " shader: " + log);
  }
  return s;
}

GLuint Renderer::Impl::link(const std::string& vs_src, const std::string& fs_src, const char* what) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vs_src, what);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, fs_src, what);
  const GLuint p = gl.CreateProgram();
  gl.AttachShader(p, vs);
  gl.AttachShader(p, fs);
  gl.LinkProgram(p);
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  GLint ok = 0;
  gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
    gl.DeleteProgram(p);
    throw RenderError(std::string("cannot link the ") + what + " program: " + log);
  }
  return p;
}

const LitProgram& Renderer::Impl::program(bool ground, bool shadows) {
  LitProgram& p = lit[ground][shadows];
  if (p.id) return p;
  const std::string header = std::string("#version 330 core\n#define GROUND ") + (ground ? "1" : "0") +
                             "\n#define SHADOWS " + (shadows ? "1" : "0") + "\n";
  p.id = link(header + kLitVertex, header + kLitFragment, ground ? "ground" : "body");
  const auto loc = [&](const char* name) { return gl.GetUniformLocation(p.id, name); };
  p.mvp = loc("u_mvp");
  p.model = loc("u_model");
  p.normal_matrix = loc("u_normal_matrix");
  p.color = loc("u_color");
  p.eye = loc("u_eye");
  p.to_light = loc("u_to_light");
  p.shadow_matrix = loc("u_shadow_matrix");
  p.normal_offset = loc("u_normal_offset");
  p.ground_u = loc("u_ground_u");
  p.ground_v = loc("u_ground_v");
  p.fog_start = loc("u_fog_start");
  p.fog_end = loc("u_fog_end");
  // Constant uniforms.
  gl.UseProgram(p.id);
  gl.Uniform1f(loc("u_ambient"), shading::kAmbient);
  gl.Uniform1f(loc("u_diffuse"), shading::kDiffuse);
  gl.Uniform1f(loc("u_specular"), shading::kSpecular);
  gl.Uniform1f(loc("u_shininess"), shading::kShininess);
  gl.Uniform1i(loc("u_shadow_map"), 0);
  gl.Uniform3f(loc("u_checker_a"), shading::kCheckerLight[0], shading::kCheckerLight[1], shading::kCheckerLight[2]);
  gl.Uniform3f(loc("u_checker_b"), shading::kCheckerDark[0], shading::kCheckerDark[1], shading::kCheckerDark[2]);
  const auto& bg = options.background;
  gl.Uniform3f(loc("u_fog_color"), bg[0], bg[1], bg[2]);
  gl.Uniform4f(p.color, 1.0f, 1.0f, 1.0f, 1.0f);
  return p;
}

GpuMesh Renderer::Impl::upload(const std::vector<float>& v, const MeshLevels& chain, bool closed) {
  GpuMesh m;
  m.closed = closed;
  m.index_count = static_cast<GLsizei>(chain.full_count);
  m.levels = chain.levels;
  to_gpu(m, v, chain.indices);
  return m;
}

GpuMesh Renderer::Impl::upload_primitive(const std::vector<MeshBuilder>& levels, const std::vector<double>& errors) {
  // The finest version first (its own index range from 0), then the coarser ones, each with its
  // vertices appended and its deviation from the full version bounded by the sum of the two
  // versions' deviations from the exact shape.
  GpuMesh m;
  m.closed = true;
  std::vector<float> v;
  std::vector<std::uint32_t> idx;
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const auto base = static_cast<std::uint32_t>(v.size() / 6);
    std::vector<std::uint32_t> level(levels[l].i.size());
    meshopt_optimizeVertexCache(level.data(), levels[l].i.data(), level.size(), levels[l].v.size() / 6);
    for (std::uint32_t& k : level) k += base;
    if (l == 0)
      m.index_count = static_cast<GLsizei>(level.size());
    else
      m.levels.push_back({static_cast<std::uint32_t>(idx.size()), static_cast<std::uint32_t>(level.size()), errors[l] + errors[0]});
    v.insert(v.end(), levels[l].v.begin(), levels[l].v.end());
    idx.insert(idx.end(), level.begin(), level.end());
  }
  to_gpu(m, v, idx);
  return m;
}

void Renderer::Impl::to_gpu(GpuMesh& m, const std::vector<float>& v, const std::vector<std::uint32_t>& idx) {
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (std::size_t k = 0; k < v.size(); k += 6) {
    const Vec3 p(v[k], v[k + 1], v[k + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  m.center = 0.5 * (lo + hi);
  m.half_extent = 0.5 * (hi - lo);
  gl.GenVertexArrays(1, &m.vao);
  gl.BindVertexArray(m.vao);
  gl.GenBuffers(1, &m.vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, m.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
  gl.GenBuffers(1, &m.ibo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ibo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(std::uint32_t)), idx.data(),
                GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<const void*>(3 * sizeof(float)));
  gl.BindVertexArray(0);
}

void Renderer::Impl::destroy(GpuMesh& m) {
  if (m.vao) gl.DeleteVertexArrays(1, &m.vao);
  if (m.vbo) gl.DeleteBuffers(1, &m.vbo);
  if (m.ibo) gl.DeleteBuffers(1, &m.ibo);
  m = GpuMesh{};
}

void Renderer::Impl::check_framebuffer(const char* what) {
  const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char b[96];
    std::snprintf(b, sizeof b, "the %s framebuffer is incomplete (status 0x%04x)", what, status);
    throw RenderError(b);
  }
}

void Renderer::Impl::check_errors(const char* where) {
  const GLenum e = gl.GetError();
  if (e == GL_NO_ERROR) return;
  while (gl.GetError() != GL_NO_ERROR) {
  }
  throw RenderError(std::string("OpenGL error ") + gl_error_name(e) + " in " + where);
}

void Renderer::Impl::setup() {
  const RenderOptions& o = options;
  GLint max_rb = 0, max_tex = 0, max_samples = 1;
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
  gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (o.width < 1 || o.height < 1 || o.width > max_rb || o.height > max_rb)
    throw RenderError("render size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                      " is outside 1.." + std::to_string(max_rb));
  samples = o.samples > 1 ? std::min(o.samples, int(max_samples)) : 1;

  // The programs of a typical frame (others link when first needed).
  program(false, o.shadows);
  if (o.ground) program(true, o.shadows);
  if (o.shadows) {
    depth_program = link(kDepthVertex, kDepthFragment, "shadow depth");
    depth_light_mvp = gl.GetUniformLocation(depth_program, "u_light_mvp");
  }

  const auto up = [&](const MeshBuilder& m, bool closed) { return upload(m.v, mesh_levels(m.v, m.i, false), closed); };
  box = up(unit_box(), true);
  // Cylinders and spheres at coarser resolutions too, chosen by the meshes' rule (the drawn
  // deviation below half a pixel, one shadow texel): a suspension link 2 cm thick, 8 m away, needs
  // 8 segments, not 32. Deviation of a radius-½ polygon of n sides: ½(1 − cos(π/n)); a UV sphere
  // adds its stacks' (n/2 stacks over π) to its slices'.
  const auto polygon = [](int n) { return 0.5 * (1.0 - std::cos(M_PI / n)); };
  cylinder = upload_primitive({unit_cylinder(32), unit_cylinder(16), unit_cylinder(8)},
                              {polygon(32), polygon(16), polygon(8)});
  sphere = upload_primitive({unit_sphere(24, 16), unit_sphere(12, 8), unit_sphere(8, 6)},
                            {polygon(24) + polygon(32), polygon(12) + polygon(16), polygon(8) + polygon(12)});
  quad = up(unit_quad(), false);

  // Colour targets.
  const auto renderbuffer = [&](GLuint& rb, GLenum format, int n) {
    gl.GenRenderbuffers(1, &rb);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rb);
    if (n > 1)
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, o.width, o.height);
    else
      gl.RenderbufferStorage(GL_RENDERBUFFER, format, o.width, o.height);
  };
  gl.GenFramebuffers(1, &resolve_fbo);
  gl.BindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  renderbuffer(resolve_color, GL_RGBA8, 1);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color);
  if (samples == 1) {
    renderbuffer(resolve_depth, GL_DEPTH_COMPONENT24, 1);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, resolve_depth);
  }
  check_framebuffer("colour");
  if (samples > 1) {
    gl.GenFramebuffers(1, &ms_fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, ms_fbo);
    renderbuffer(ms_color, GL_RGBA8, samples);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, ms_color);
    renderbuffer(ms_depth, GL_DEPTH_COMPONENT24, samples);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, ms_depth);
    check_framebuffer("multisampled colour");
  }
  // Shadow map: depth with bilinear comparison (2×2 PCF), depth 1 (lit) outside.
  if (o.shadows) {
    shadow_size = std::clamp(o.shadow_map_size, 16, int(max_tex));
    gl.GenTextures(1, &shadow_texture);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, shadow_texture);
    // 16 bits: the depth range is fitted to the casters (mm-sized steps are plenty), and half the
    // memory of 24 bits makes clearing, writing and sampling measurably faster on llvmpipe.
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT16, shadow_size, shadow_size, 0, GL_DEPTH_COMPONENT,
                 GL_UNSIGNED_SHORT, nullptr);
    const float border[4] = {1.0f, 1.0f, 1.0f, 1.0f};
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    gl.TexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, border);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    gl.BindTexture(GL_TEXTURE_2D, 0);
    gl.GenFramebuffers(1, &shadow_fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_texture, 0);
    gl.DrawBuffer(GL_NONE);
    gl.ReadBuffer(GL_NONE);
    check_framebuffer("shadow map");
  }
  // The first image is the background (read() before draw()).
  gl.BindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  gl.Viewport(0, 0, o.width, o.height);
  gl.ClearColor(o.background[0], o.background[1], o.background[2], 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT);
  gl.DepthFunc(GL_LESS);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
  check_errors("the renderer's setup");

  prepared.reserve(64);
  order.reserve(64);
  scratch.resize(std::size_t(o.width) * o.height * 4);
  image.width = o.width;
  image.height = o.height;
  image.rgba.resize(scratch.size());
}

Renderer::Impl::~Impl() {
  try {
    context.make_current();
  } catch (const RenderError&) {
    return;  // the context goes with GlContext's destructor anyway
  }
  destroy(box);
  destroy(cylinder);
  destroy(sphere);
  destroy(quad);
  for (auto& [path, m] : meshes) destroy(m);
  const GLuint fbos[] = {ms_fbo, resolve_fbo, shadow_fbo};
  for (GLuint f : fbos)
    if (f) gl.DeleteFramebuffers(1, &f);
  const GLuint rbs[] = {ms_color, ms_depth, resolve_color, resolve_depth};
  for (GLuint r : rbs)
    if (r) gl.DeleteRenderbuffers(1, &r);
  if (shadow_texture) gl.DeleteTextures(1, &shadow_texture);
  for (auto& row : lit)
    for (LitProgram& p : row)
      if (p.id) gl.DeleteProgram(p.id);
  if (depth_program) gl.DeleteProgram(depth_program);
}

const GpuMesh& Renderer::Impl::mesh_for(const DrawItem& item) {
  switch (item.shape) {
    case DrawItem::Shape::Box: return box;
    case DrawItem::Shape::Cylinder: return cylinder;
    case DrawItem::Shape::Sphere: return sphere;
    case DrawItem::Shape::Mesh: break;
  }
  if (const auto it = meshes.find(item.mesh_path); it != meshes.end()) return it->second;
  const std::shared_ptr<const MeshData> data = MeshCache::shared().get(item.mesh_path);
  return meshes.emplace(item.mesh_path, upload(data->vertices, data->drawn, data->closed)).first->second;
}

// ---------------------------------------------------------------------------------------------

Renderer::Renderer(const RenderOptions& options) : impl_(std::make_unique<Impl>(options)) { impl_->setup(); }

Renderer::~Renderer() = default;

void Renderer::draw(const std::vector<DrawItem>& items, const Camera& camera) {
  Impl& m = *impl_;
  const GlFunctions& gl = m.gl;
  const RenderOptions& o = m.options;
  m.context.make_current();

  if (!(camera.near_m > 0 && camera.far_m > camera.near_m && camera.fov_deg > 0 && camera.fov_deg < 180))
    throw RenderError("camera needs 0 < near < far and 0 < fov < 180 degrees");
  if (!((camera.target - camera.eye).norm() > 0)) throw RenderError("camera eye and target coincide");
  const Mat4d V = look_at(camera.eye, camera.target, camera.up);
  const Mat4d P = perspective(camera.fov_deg * M_PI / 180.0, double(o.width) / o.height, camera.near_m, camera.far_m);
  const Mat4d PV = P * V;
  const double pixels_per_radian = 0.5 * o.height / std::tan(0.5 * camera.fov_deg * M_PI / 180.0);

  // 1. Per item matrices and bounds (meshes are loaded/uploaded here, before any drawing).
  m.prepared.clear();
  m.stats = {};
  for (const DrawItem& item : items) {
    const Vec3& s = item.scale;
    if (!(s.allFinite() && s.cwiseAbs().minCoeff() > 0) || !item.X_WG.p.allFinite() || !item.X_WG.R.allFinite())
      continue;  // degenerate or not finite: nothing to draw
    const GpuMesh& mesh = m.mesh_for(item);
    Impl::Prepared p;
    p.mesh = &mesh;
    const Mat4d M = model_matrix(item.X_WG, s);
    p.model = M.cast<float>();
    p.mvp = (PV * M).cast<float>();
    p.normal = (item.X_WG.R * s.cwiseInverse().asDiagonal()).cast<float>();
    p.center = item.X_WG * s.cwiseProduct(mesh.center);
    p.radius = s.cwiseProduct(mesh.half_extent).norm();
    p.eye_distance = (p.center - camera.eye).norm();
    // The scale of the mesh's deviation: a cylinder's is radial (its sides are exact along z).
    p.scale = item.shape == DrawItem::Shape::Cylinder ? std::max(std::abs(s.x()), std::abs(s.y())) : s.cwiseAbs().maxCoeff();
    p.rgba = item.rgba;
    p.mirrored = s.prod() * item.X_WG.R.determinant() < 0;
    m.prepared.push_back(p);
  }

  // The view frustum's six planes, inward (rows of P V combined, Gribb and Hartmann), normalized
  // so that a plane's value at a point is its distance. An item is outside the view when its
  // bounding sphere is wholly outside one plane; its shadow cannot reach the view when, besides,
  // the light does not travel towards that plane's inside (the sphere swept along the light stays
  // outside it).
  std::array<Eigen::Vector4d, 6> planes;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector4d plane = PV.row(3).transpose() + (k % 2 ? -1.0 : 1.0) * PV.row(k / 2).transpose();
    planes[k] = plane / plane.head<3>().norm();
  }
  const Vec3 light = o.light_direction.norm() > 0 ? o.light_direction.normalized() : Vec3(0, 0, -1);
  const auto outside = [&](const Impl::Prepared& p, bool swept) {
    if (!o.frustum_culling) return false;
    for (const Eigen::Vector4d& plane : planes)
      if (plane.head<3>().dot(p.center) + plane(3) < -p.radius && (!swept || plane.head<3>().dot(light) <= 0.0))
        return true;
    return false;
  };
  const auto outside_view = [&](const Impl::Prepared& p) { return outside(p, false); };
  for (Impl::Prepared& p : m.prepared) {
    p.caster = p.rgba[3] >= 0.5f && !outside(p, true);
    if (p.rgba[3] >= 0.5f && !p.caster) ++m.stats.shadow_culled;
  }

  // 2. Shadow pass: an orthographic light camera around the casters (alpha >= 0.5, and a shadow
  // that can reach the view).
  Mat4d shadow_matrix = Mat4d::Identity();
  double texel_world = 0.0;
  bool shadows = false;
  if (o.shadows) {
    // Light-space axes: the map's rows follow the picture's rows as far as the light allows
    // (camera right projected across the light), so that neighbouring pixels read neighbouring
    // texels — llvmpipe's shadow lookups are bound by memory traffic.
    const Vec3 right = V.block<1, 3>(0, 0).transpose();
    Vec3 a = right - right.dot(light) * light;
    a = a.norm() > 1e-3 ? a.normalized() : any_perpendicular(light);
    const Vec3 b = light.cross(a);
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, d0 = INFINITY, d1 = -INFINITY;
    double nearest = INFINITY;  // the nearest caster's distance from the eye (it sizes the map below)
    for (const Impl::Prepared& p : m.prepared) {
      if (!p.caster) continue;
      shadows = true;
      nearest = std::min(nearest, std::max(p.eye_distance - p.radius, camera.near_m));
      const double x = a.dot(p.center), y = b.dot(p.center), d = light.dot(p.center);
      x0 = std::min(x0, x - p.radius), x1 = std::max(x1, x + p.radius);
      y0 = std::min(y0, y - p.radius), y1 = std::max(y1, y + p.radius);
      d0 = std::min(d0, d - p.radius), d1 = std::max(d1, d + p.radius);
    }
    if (shadows) {
      // The map spans the casters' extent along each axis (no unused texels to clear).
      const double hx = 0.51 * (x1 - x0) + 1e-6, hy = 0.51 * (y1 - y0) + 1e-6;
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      const double margin = 0.01 * (d1 - d0) + 1e-4;
      d0 -= margin, d1 += margin;
      Mat4d L = Mat4d::Identity();  // world -> light clip coordinates
      L.block<1, 3>(0, 0) = a.transpose() / hx;
      L(0, 3) = -cx / hx;
      L.block<1, 3>(1, 0) = b.transpose() / hy;
      L(1, 3) = -cy / hy;
      L.block<1, 3>(2, 0) = 2.0 * light.transpose() / (d1 - d0);
      L(2, 3) = -(d1 + d0) / (d1 - d0);
      // The map's resolution follows the picture: a texel is one pixel's footprint at the nearest
      // caster (finer cannot sharpen an edge the 2×2 PCF draws over about a pixel; on the J-turn's
      // camera the map is 651² at 640×480, 732² at 960×540), at most shadow_map_size per side, in
      // the lower-left corner of the texture (the rest stays cleared to depth 1: lit, like the
      // border; the casters' box has a 2 % margin, so the 2×2 lookups at its edge read lit texels).
      const double want = nearest / pixels_per_radian;
      const int sx = std::clamp(int(std::ceil(2.0 * hx / want)), 16, m.shadow_size);
      const int sy = std::clamp(int(std::ceil(2.0 * hy / want)), 16, m.shadow_size);
      Mat4d bias = Mat4d::Identity();
      bias(0, 0) = bias(0, 3) = 0.5 * sx / m.shadow_size;
      bias(1, 1) = bias(1, 3) = 0.5 * sy / m.shadow_size;
      bias(2, 2) = bias(2, 3) = 0.5;
      shadow_matrix = bias * L;
      texel_world = std::max(2.0 * hx / sx, 2.0 * hy / sy);

      gl.BindFramebuffer(GL_FRAMEBUFFER, m.shadow_fbo);
      gl.Viewport(0, 0, sx, sy);
      gl.Enable(GL_DEPTH_TEST);
      gl.DepthMask(GL_TRUE);
      gl.Disable(GL_BLEND);
      gl.Enable(GL_POLYGON_OFFSET_FILL);
      gl.PolygonOffset(2.0f, 2.0f);
      gl.CullFace(GL_FRONT);  // closed bodies store their back faces: no acne on lit faces, half the fill
      gl.Clear(GL_DEPTH_BUFFER_BIT);  // the whole texture (a clear ignores the viewport)
      gl.UseProgram(m.depth_program);
      m.triangles = &m.stats.shadow_triangles;
      for (const Impl::Prepared& p : m.prepared) {
        if (!p.caster) continue;
        const Mat4f light_mvp = (L * p.model.cast<double>()).cast<float>();
        gl.UniformMatrix4fv(m.depth_light_mvp, 1, GL_FALSE, light_mvp.data());
        if (p.mesh->closed)
          gl.Enable(GL_CULL_FACE);
        else
          gl.Disable(GL_CULL_FACE);  // open or unreliably wound meshes cast from both sides
        gl.FrontFace(p.mirrored ? GL_CW : GL_CCW);
        // A deviation below one texel of the map does not change it.
        m.draw_mesh(*p.mesh, p.scale, o.level_of_detail ? texel_world : 0.0);
      }
      gl.Disable(GL_POLYGON_OFFSET_FILL);
      gl.CullFace(GL_BACK);
      gl.FrontFace(GL_CCW);
    }
  }

  // 3. Main pass.
  m.triangles = &m.stats.triangles;
  gl.BindFramebuffer(GL_FRAMEBUFFER, m.samples > 1 ? m.ms_fbo : m.resolve_fbo);
  gl.Viewport(0, 0, o.width, o.height);
  gl.ClearColor(o.background[0], o.background[1], o.background[2], 1.0f);
  gl.DepthMask(GL_TRUE);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_DEPTH_TEST);
  gl.Disable(GL_BLEND);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, shadows ? m.shadow_texture : 0);
  const Mat4f shadow_f = shadow_matrix.cast<float>();
  const auto frame_uniforms = [&](const LitProgram& p) {
    gl.UseProgram(p.id);
    gl.Uniform3f(p.eye, float(camera.eye.x()), float(camera.eye.y()), float(camera.eye.z()));
    gl.Uniform3f(p.to_light, float(-light.x()), float(-light.y()), float(-light.z()));
    if (shadows) {
      gl.UniformMatrix4fv(p.shadow_matrix, 1, GL_FALSE, shadow_f.data());
      gl.Uniform1f(p.normal_offset, float(1.5 * texel_world));
    }
  };
  const LitProgram& body = m.program(false, shadows);
  frame_uniforms(body);
  const auto draw_item = [&](const Impl::Prepared& p) {
    if (outside_view(p)) {
      ++m.stats.culled;
      return;
    }
    gl.UniformMatrix4fv(body.mvp, 1, GL_FALSE, p.mvp.data());
    gl.UniformMatrix4fv(body.model, 1, GL_FALSE, p.model.data());
    gl.UniformMatrix3fv(body.normal_matrix, 1, GL_FALSE, p.normal.data());
    gl.Uniform4f(body.color, p.rgba[0], p.rgba[1], p.rgba[2], p.rgba[3]);
    if (p.mesh->closed)
      gl.Enable(GL_CULL_FACE);
    else
      gl.Disable(GL_CULL_FACE);
    gl.FrontFace(p.mirrored ? GL_CW : GL_CCW);
    // The simplified mesh where its deviation projects below half a pixel at the item's nearest
    // point (focal length in pixels over the distance).
    const double nearest = std::max(p.eye_distance - p.radius, camera.near_m);
    m.draw_mesh(*p.mesh, p.scale, o.level_of_detail ? 0.5 * nearest / pixels_per_radian : 0.0);
  };
  m.order.clear();
  for (std::size_t k = 0; k < m.prepared.size(); ++k) {
    if (m.prepared[k].rgba[3] < 1.0f)
      m.order.push_back(static_cast<int>(k));
    else
      draw_item(m.prepared[k]);
  }
  gl.FrontFace(GL_CCW);

  // The ground after the opaque bodies (the depth test rejects what they cover before shading).
  if (o.ground) {
    const LitProgram& g = m.program(true, shadows);
    frame_uniforms(g);
    const Vec3 n = o.ground_normal.norm() > 0 ? o.ground_normal.normalized() : Vec3::UnitZ();
    const Vec3 gu = any_perpendicular(n), gv = n.cross(gu);
    const Vec3 foot = camera.eye - (n.dot(camera.eye) - o.ground_height) * n;  // under the eye
    const double extent = camera.far_m;
    Mat4d G = Mat4d::Identity();
    G.block<3, 1>(0, 0) = extent * gu;
    G.block<3, 1>(0, 1) = extent * gv;
    G.block<3, 1>(0, 2) = n;
    G.block<3, 1>(0, 3) = foot;
    Mat3f normal;
    normal << gu.cast<float>(), gv.cast<float>(), n.cast<float>();
    const Mat4f model = G.cast<float>(), mvp = (PV * G).cast<float>();
    gl.UniformMatrix4fv(g.mvp, 1, GL_FALSE, mvp.data());
    gl.UniformMatrix4fv(g.model, 1, GL_FALSE, model.data());
    gl.UniformMatrix3fv(g.normal_matrix, 1, GL_FALSE, normal.data());
    const Vec3 tu = gu / shading::kTile, tv = gv / shading::kTile;
    gl.Uniform3f(g.ground_u, float(tu.x()), float(tu.y()), float(tu.z()));
    gl.Uniform3f(g.ground_v, float(tv.x()), float(tv.y()), float(tv.z()));
    gl.Uniform1f(g.fog_start, float(shading::kFogStart * camera.far_m));
    gl.Uniform1f(g.fog_end, float(shading::kFogEnd * camera.far_m));
    gl.Disable(GL_CULL_FACE);
    m.draw_mesh(m.quad);
  }

  // Transparent items, farthest first, blended, without depth writes.
  if (!m.order.empty()) {
    std::sort(m.order.begin(), m.order.end(),
              [&](int i, int j) { return m.prepared[i].eye_distance > m.prepared[j].eye_distance; });
    gl.UseProgram(body.id);
    gl.Enable(GL_BLEND);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);  // keep alpha 1
    gl.DepthMask(GL_FALSE);
    for (int k : m.order) draw_item(m.prepared[k]);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.FrontFace(GL_CCW);
  }
  gl.BindVertexArray(0);

  // 4. Resolve.
  if (m.samples > 1) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.ms_fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.resolve_fbo);
    gl.BlitFramebuffer(0, 0, o.width, o.height, 0, 0, o.width, o.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, m.resolve_fbo);  // the frame, bound for reading
  m.check_errors("Renderer::draw");
}

Renderer::FrameStats Renderer::stats() const { return impl_->stats; }

int Renderer::gl_instance() const { return impl_->context.instance(); }

void Renderer::finish() {
  impl_->context.make_current();
  impl_->gl.Finish();
}

const Image& Renderer::read() {
  Impl& m = *impl_;
  m.context.make_current();
  const int w = m.options.width, h = m.options.height;
  m.gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.resolve_fbo);
  m.gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  m.gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, m.scratch.data());
  m.check_errors("Renderer::read");
  const std::size_t row = std::size_t(w) * 4;
  for (int y = 0; y < h; ++y)
    std::memcpy(m.image.rgba.data() + std::size_t(y) * row, m.scratch.data() + std::size_t(h - 1 - y) * row, row);
  return m.image;
}

}  // namespace loopsim::render
