// Golden images: example mechanisms from a fixed camera, compared by maximum channel difference
// and the count of differing pixels. A failing comparison writes the rendered frame and a diff
// image next to the test binary. Regenerate deliberately with tools/update-goldens (which sets
// LOOPSIM_UPDATE_GOLDENS=1 for this test).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "dynamics/kinematics.hpp"
#include "render/draw_list.hpp"
#include "render/image_diff.hpp"
#include "render/png_io.hpp"
#include "render/renderer.hpp"
#include "test_util.hpp"

namespace loopsim::render {
namespace {

namespace fs = std::filesystem;

const fs::path kGoldens = fs::path(LOOPSIM_TEST_DATA) / "render" / "goldens";

void golden(const std::string& name, const std::string& model_path, const std::map<std::string, double>& joints,
            const Camera& camera) {
  Diagnostics d;
  const Model m = load_model(model_path, {}, d);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  Renderer r(o);
  r.draw(build_scene(m, link_poses(m, forward_kinematics(m, joints))), camera);
  const Image& image = r.read();
  const fs::path file = kGoldens / (name + ".png");
  if (std::getenv("LOOPSIM_UPDATE_GOLDENS")) {
    fs::create_directories(kGoldens);
    write_png(file.string(), image, 9);
    GTEST_SKIP() << "golden written: " << file;
  }
  ASSERT_TRUE(fs::exists(file)) << file << " is missing: run tools/update-goldens";
  const Image want = read_png(file.string());
  const ImageDifference diff = compare_images(image, want, 16);
  // llvmpipe is deterministic for one binary and machine; across CPUs (vector widths) and Mesa
  // builds, edges can differ by a few levels. Allow 16 levels per channel anywhere and 0.5 % of the
  // pixels beyond that — a moved or recoloured body changes far more.
  const long allowed = o.width * o.height / 200;
  if (diff.differing_pixels > allowed) {
    write_png(name + ".rendered.png", image);
    write_diff_image(name + ".diff.png", image, want);
  }
  EXPECT_LE(diff.differing_pixels, allowed) << "max channel difference " << diff.max_channel_difference << "; see "
                                            << fs::absolute(name + ".diff.png");
}

TEST(Golden, FourBar) {
  Camera c;
  c.eye = Vec3(1.5, -5.0, 3.0);
  c.target = Vec3(1.5, 2.0, 0.0);
  c.up = Vec3::UnitY();
  golden("four_bar", test::models("examples/four_bar.urdf"), {}, c);
}

TEST(Golden, SpatialSliderCrank) {
  Camera c;
  c.eye = Vec3(1.2, -1.0, 0.9);
  c.target = Vec3(0.3, 0.15, 0.15);
  golden("spatial_slider_crank", test::models("examples/spatial_slider_crank.urdf"), {}, c);
}

// The full vehicle at its design pose (meshes through assimp: body shell, windows, tyres with
// their tread, spoked rims; primitives for the links), seen from the front left.
TEST(Golden, Vehicle) {
  Camera c;
  c.eye = Vec3(3.2, 3.6, 1.9);
  c.target = Vec3(-1.3, 0.0, 0.45);
  golden("vehicle", test::models("vehicle/vehicle_18.urdf"), {}, c);
}

}  // namespace
}  // namespace loopsim::render
