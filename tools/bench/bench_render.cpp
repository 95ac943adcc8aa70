// Renderer benchmarks (Google Benchmark): milliseconds per frame by stage at 640×480 and
// 1280×720 — draw (20 bodies and one 1280-triangle mesh, lit checker ground, 2048² shadow map,
// 4× MSAA, waited for so that llvmpipe's rasterizer threads are included), readback
// (glReadPixels + row flip), and PNG encoding at deflate level 1 (libdeflate). Real (wall) time: llvmpipe draws on
// its own threads. Medians:
//   build/loopsim_bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <GL/gl.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dynamics/kinematics.hpp"
#include "model/model.hpp"
#include "parse/urdf.hpp"
#include "render/draw_list.hpp"
#include "render/png_io.hpp"
#include "render/renderer.hpp"

namespace loopsim::render {
namespace {

namespace fs = std::filesystem;

// An icosphere of 20·4^levels triangles (3: 1 280; 8: 1 310 720) as a binary STL file in the
// temporary folder, written once per process.
std::string icosphere_stl(int levels = 3) {
  static std::map<int, std::string> paths;
  if (const auto it = paths.find(levels); it != paths.end()) return it->second;
  const std::string path = [levels] {
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                           {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                         {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                         {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (Vec3& p : v) p.normalize();
    for (int level = 0; level < levels; ++level) {
      std::map<std::pair<int, int>, int> mid;
      const auto midpoint = [&](int a, int b) {
        const auto key = std::minmax(a, b);
        if (const auto it = mid.find(key); it != mid.end()) return it->second;
        v.push_back((v[a] + v[b]).normalized());
        return mid[key] = static_cast<int>(v.size()) - 1;
      };
      std::vector<std::array<int, 3>> g;
      for (const auto& [a, b, c] : f) {
        const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
        g.insert(g.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
      }
      f = std::move(g);
    }
    const std::string file =
        (fs::temp_directory_path() / ("loopsim_bench_icosphere_" + std::to_string(levels) + ".stl")).string();
    std::FILE* out = std::fopen(file.c_str(), "wb");
    if (!out) throw RenderError("cannot write " + file);
    char header[80] = "loopsim benchmark icosphere";
    std::fwrite(header, 1, 80, out);
    const auto count = static_cast<std::uint32_t>(f.size());
    std::fwrite(&count, 4, 1, out);
    for (const auto& [a, b, c] : f) {
      const Vec3 n = (v[b] - v[a]).cross(v[c] - v[a]).normalized();
      float data[12];
      for (int k = 0; k < 3; ++k) data[k] = float(n[k]);
      for (int k = 0; k < 3; ++k) data[3 + k] = float(v[a][k]), data[6 + k] = float(v[b][k]), data[9 + k] = float(v[c][k]);
      const std::uint16_t attribute = 0;
      std::fwrite(data, 4, 12, out);
      std::fwrite(&attribute, 2, 1, out);
    }
    std::fclose(out);
    return file;
  }();
  return paths[levels] = path;
}

// A mechanism-sized scene: 20 primitives (a 5 × 4 array of links, joints and bobs) and the mesh.
std::vector<DrawItem> scene() {
  std::vector<DrawItem> items;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) {
      DrawItem d;
      const int k = i * 4 + j;
      d.shape = k % 3 == 0 ? DrawItem::Shape::Box : k % 3 == 1 ? DrawItem::Shape::Cylinder : DrawItem::Shape::Sphere;
      d.X_WG.p = Vec3(-2.0 + i, -1.5 + j, 0.4 + 0.3 * ((i + j) % 3));
      d.X_WG.R = rotation_from_rpy(Vec3(0.3 * i, 0.2 * j, 0.1 * k));
      d.scale = d.shape == DrawItem::Shape::Box ? Vec3(0.6, 0.2, 0.3)
                : d.shape == DrawItem::Shape::Cylinder ? Vec3(0.15, 0.15, 0.8)
                                                       : Vec3::Constant(0.35);
      d.rgba = {0.3f + 0.03f * k, 0.5f, 0.9f - 0.03f * k, 1.0f};
      items.push_back(d);
    }
  DrawItem mesh;
  mesh.shape = DrawItem::Shape::Mesh;
  mesh.mesh_path = icosphere_stl();
  mesh.X_WG.p = Vec3(0.0, 0.0, 1.6);
  mesh.scale = Vec3::Constant(0.5);
  mesh.rgba = {0.85f, 0.6f, 0.2f, 1.0f};
  items.push_back(mesh);
  return items;
}

RenderOptions options(const benchmark::State& state) {
  RenderOptions o;
  o.width = static_cast<int>(state.range(0));
  o.height = static_cast<int>(state.range(1));
  o.shadow_map_size = 2048;
  o.samples = static_cast<int>(state.range(2));
  return o;
}

Camera camera() {
  Camera c;
  c.eye = Vec3(5.0, -5.0, 3.5);
  c.target = Vec3(0.0, 0.0, 0.5);
  return c;
}

// Waits until the frame is drawn: reading one pixel of the resolved image (draw() leaves it bound
// for reading) waits for the frame's work, as glFinish does (both measured the same).

void BM_Draw(benchmark::State& state) {
  Renderer r(options(state));
  const auto items = scene();
  r.draw(items, camera());  // shader variants are compiled on first use
  r.finish();
  for (auto _ : state) {
    r.draw(items, camera());
    r.finish();
  }
}

void BM_Readback(benchmark::State& state) {
  Renderer r(options(state));
  const auto items = scene();
  r.draw(items, camera());
  r.finish();
  for (auto _ : state) benchmark::DoNotOptimize(r.read().rgba.data());
}

void BM_Frame(benchmark::State& state) {  // draw + readback, what a frame sequence pays for GL
  Renderer r(options(state));
  const auto items = scene();
  r.draw(items, camera());
  r.read();
  for (auto _ : state) {
    r.draw(items, camera());
    benchmark::DoNotOptimize(r.read().rgba.data());
  }
}

void BM_EncodePng(benchmark::State& state) {
  Renderer r(options(state));
  r.draw(scene(), camera());
  const Image image = r.read();
  const std::string file = (fs::temp_directory_path() / "loopsim_bench_frame.png").string();
  for (auto _ : state) write_png(file, image, 1);
  state.counters["bytes"] = static_cast<double>(fs::file_size(file));
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({640, 480, 4})->Args({1280, 720, 4})->Unit(benchmark::kMillisecond)->UseRealTime();
}

// Scene build: visuals and link poses of the spatial slider-crank example into draw items (no GL).
void BM_BuildScene(benchmark::State& state) {
  Diagnostics d;
  const Model m = load_model(std::string(LOOPSIM_MODELS_DIR) + "/examples/spatial_slider_crank.urdf", {}, d);
  const auto X = link_poses(m, forward_kinematics(m));
  for (auto _ : state) benchmark::DoNotOptimize(build_scene(m, X).data());
}

// The headline scene: the 18-body vehicle (models/vehicle/vehicle.urdf, ~14 k triangles, the
// tyres' tread most of them) at its design pose, seen as the J-turn scene's follow camera sees it
// (offset −6.5, 4.5, 2.6 m from the chassis, 45° field of view), 1024² shadow map, no MSAA: the
// scene's own settings. Args: width, height, shadows. Draw only (waited for), and a whole frame
// (draw, readback, PNG at level 1 written to a file) as loopsim pays for it on one thread.
struct Vehicle {
  Model model;
  std::vector<DrawItem> items;
  Camera camera;
  Vehicle() {
    Diagnostics d;
    model = load_model(std::string(LOOPSIM_MODELS_DIR) + "/vehicle/vehicle.urdf", {}, d);
    const auto X = link_poses(model, forward_kinematics(model));
    items = build_scene(model, X);
    const Vec3 chassis = X[model.find_link("chassis")].p;
    camera.target = chassis;
    camera.eye = chassis + Vec3(-6.5, 4.5, 2.6);
    camera.fov_deg = 45;
  }
};

const Vehicle& vehicle() {
  static const Vehicle v;
  return v;
}

RenderOptions vehicle_options(const benchmark::State& state) {
  RenderOptions o;
  o.width = static_cast<int>(state.range(0));
  o.height = static_cast<int>(state.range(1));
  o.shadows = state.range(2) != 0;
  return o;
}

void BM_VehicleDraw(benchmark::State& state) {
  const Vehicle& v = vehicle();
  Renderer r(vehicle_options(state));
  r.draw(v.items, v.camera);
  r.finish();
  for (auto _ : state) {
    r.draw(v.items, v.camera);
    r.finish();
  }
  state.counters["triangles"] = static_cast<double>(r.stats().triangles);
  state.counters["shadow_triangles"] = static_cast<double>(r.stats().shadow_triangles);
}

void BM_VehicleFrame(benchmark::State& state) {
  const Vehicle& v = vehicle();
  Renderer r(vehicle_options(state));
  const std::string file = (fs::temp_directory_path() / "loopsim_bench_vehicle.png").string();
  r.draw(v.items, v.camera);
  r.read();
  for (auto _ : state) {
    r.draw(v.items, v.camera);
    write_png(file, r.read(), 1);
  }
}

void vehicle_sizes(benchmark::internal::Benchmark* b) {
  b->Args({640, 480, 1})->Args({960, 540, 1})->Args({640, 480, 0})->Args({960, 540, 0})
      ->Unit(benchmark::kMillisecond)->UseRealTime();
}

// One link carrying a mesh of 1 310 720 triangles (an icosphere of 8 subdivisions, 1 m across) at
// three distances from a 640×480 camera: near (filling the picture), at 10 m and at 40 m. Args: the
// distance in m, level of detail on (1, the default) or off.
DrawItem million_triangle_link() {
  DrawItem mesh;
  mesh.shape = DrawItem::Shape::Mesh;
  mesh.mesh_path = icosphere_stl(8);
  mesh.X_WG.p = Vec3(0.0, 0.0, 1.0);
  mesh.scale = Vec3::Constant(0.5);
  mesh.rgba = {0.85f, 0.6f, 0.2f, 1.0f};
  return mesh;
}

// Draws the items once (loads, simplifies and uploads the meshes), then times draws waited for.
void time_draws(benchmark::State& state, const RenderOptions& o, const std::vector<DrawItem>& items, const Camera& c) {
  Renderer r(o);
  r.draw(items, c);
  r.finish();
  for (auto _ : state) {
    r.draw(items, c);
    r.finish();
  }
  state.counters["triangles"] = static_cast<double>(r.stats().triangles);
}

void BM_MillionTriangles(benchmark::State& state) {
  const DrawItem mesh = million_triangle_link();
  Camera c;
  c.target = mesh.X_WG.p;
  c.eye = c.target + double(state.range(0)) * Vec3(0.6, -0.6, 0.52).normalized();
  RenderOptions o;
  o.level_of_detail = state.range(1) != 0;
  time_draws(state, o, {mesh}, c);
}

// The same link 2 m behind the camera (which looks away from it, upwards, the light shining down):
// outside the view frustum, and its shadow cannot reach it either, so with culling (first arg 1,
// the default) it is drawn in neither pass; without (0) it is drawn and clipped away. Level of
// detail on (second arg 1) or off.
void BM_MillionTrianglesBehind(benchmark::State& state) {
  const DrawItem mesh = million_triangle_link();
  Camera c;
  c.eye = mesh.X_WG.p + 2.0 * Vec3(0.6, -0.6, 0.52).normalized();
  c.target = c.eye + (c.eye - mesh.X_WG.p);
  RenderOptions o;
  o.frustum_culling = state.range(0) != 0;
  o.level_of_detail = state.range(1) != 0;
  time_draws(state, o, {mesh}, c);
}

BENCHMARK(BM_BuildScene)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Draw)->Apply(sizes)->Args({640, 480, 1})->Args({1280, 720, 1});
BENCHMARK(BM_Readback)->Apply(sizes);
BENCHMARK(BM_Frame)->Apply(sizes);
BENCHMARK(BM_EncodePng)->Apply(sizes);
BENCHMARK(BM_VehicleDraw)->Apply(vehicle_sizes);
BENCHMARK(BM_VehicleFrame)->Apply(vehicle_sizes);
BENCHMARK(BM_MillionTriangles)->Args({2, 1})->Args({10, 1})->Args({40, 1})->Args({2, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MillionTrianglesBehind)->Args({1, 1})->Args({0, 1})->Args({1, 0})->Args({0, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace loopsim::render

BENCHMARK_MAIN();
