// FrameWriter (app/frame_writer.hpp): frames drawn by one or by two threads are the same files;
// a frame that cannot be written stops the frames, is an error, and leaves the folder with an
// index that lists exactly the frame files in it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "test_util.hpp"

#if LOOPSIM_WITH_RENDER
#include "app/frame_writer.hpp"
#include "dynamics/kinematics.hpp"
#include "parse/urdf.hpp"
#endif

namespace loopsim {
namespace {

namespace fs = std::filesystem;

#if LOOPSIM_WITH_RENDER

std::string bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The vehicle (meshes, primitives, shadows, the follow camera) at its design pose, every link
// turned and moved a little more at each frame, so that every frame differs from the others.
struct MovingVehicle {
  Model model;
  std::vector<Transform> X0;
  render::FrameSettings settings;
  MovingVehicle() {
    Diagnostics d;
    model = load_model(test::models("vehicle/vehicle.urdf"), {}, d);
    X0 = link_poses(model, forward_kinematics(model));
    RenderSettings r;
    r.width = 160;
    r.height = 120;
    r.camera_mode = RenderSettings::CameraMode::Follow;
    r.follow_link = "chassis";
    r.follow_offset = Vec3(-6.5, 4.5, 2.6);
    settings = render::frame_settings(r);
  }
  std::vector<Transform> at(int frame) const {
    std::vector<Transform> X = X0;
    for (size_t l = 0; l < X.size(); ++l) {
      const double a = 0.05 * frame * (1.0 + 0.1 * double(l));
      X[l].R = Eigen::AngleAxisd(a, Vec3(0.3, 0.2, 1.0).normalized()).toRotationMatrix() * X[l].R;
      X[l].p += Vec3(0.2 * frame, 0.01 * frame * double(l % 3), 0.0);
    }
    return X;
  }
};

void write_frames(const MovingVehicle& v, const fs::path& dir, int threads, int frames) {
  FrameWriter w(v.model, v.settings, dir, threads);
  EXPECT_EQ(w.draw_threads(), threads);
  for (int k = 0; k < frames; ++k) w.frame(k / 30.0, v.at(k), std::nan(""));
  w.finish();
  EXPECT_EQ(w.frames(), frames);
}

TEST(FrameWriter, OneAndTwoDrawingThreadsWriteTheSameFiles) {
  // Each drawing thread has its own context, in its own copy of Mesa (gl_context.hpp); llvmpipe
  // is deterministic, so whichever thread draws a frame, and in whatever order the frames
  // complete, the files must be the same bytes.
  const MovingVehicle v;
  const fs::path dir = test::fresh_dir("frame_writer_threads");
  constexpr int kFrames = 24;
  write_frames(v, dir / "one", 1, kFrames);
  write_frames(v, dir / "two", 2, kFrames);
  for (int k = 0; k < kFrames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", k);
    const std::string one = bytes(dir / "one" / "frames" / name);
    ASSERT_FALSE(one.empty()) << name;
    EXPECT_EQ(one, bytes(dir / "two" / "frames" / name)) << name;
    if (k > 0) {
      char previous[32];
      std::snprintf(previous, sizeof previous, "frame_%06d.png", k - 1);
      EXPECT_NE(one, bytes(dir / "one" / "frames" / previous)) << "the frames move: " << name;
    }
  }
  EXPECT_EQ(bytes(dir / "one" / "frames" / "index.csv"), bytes(dir / "two" / "frames" / "index.csv"));
  EXPECT_EQ(test::read_text(dir / "two" / "frames" / "index.csv").rfind("frame,time\n0,0\n1,", 0), 0u);
  fs::remove_all(dir);
}

TEST(FrameWriter, AFrameThatCannotBeWrittenStopsTheFramesAndTheIndexListsEveryFile) {
  // Frame 5's temporary file name is taken by a folder: its PNG cannot be opened. The frames before
  // it are whole and listed; frames after it that the other thread had already written are
  // removed (the index has no gap, and no file is left unlisted); the error names the file.
  const MovingVehicle v;
  const fs::path dir = test::fresh_dir("frame_writer_fail");
  constexpr int kFrames = 16, kBad = 5;
  for (int threads : {1, 2}) {
    const fs::path out = dir / std::to_string(threads);
    std::string error;
    {
      FrameWriter w(v.model, v.settings, out, threads);
      fs::create_directories(out / "frames" / "frame_000005.png.tmp");
      try {
        for (int k = 0; k < kFrames; ++k) w.frame(k / 30.0, v.at(k), std::nan(""));
        w.finish();
      } catch (const std::exception& e) {
        error = e.what();
      }
      if (error.empty()) {
        try {
          w.finish();
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
    }
    EXPECT_NE(error.find("frame_000005.png.tmp"), std::string::npos) << threads << " threads: " << error;
    const std::string index = test::read_text(out / "frames" / "index.csv");
    EXPECT_EQ(std::count(index.begin(), index.end(), '\n'), kBad + 1) << index;
    int pngs = 0;
    for (const auto& e : fs::directory_iterator(out / "frames"))
      if (e.path().extension() == ".png") {
        ++pngs;
        const int k = std::stoi(e.path().stem().string().substr(6));
        EXPECT_LT(k, kBad) << e.path() << " is not listed";
      }
    EXPECT_EQ(pngs, kBad) << threads << " threads";
  }
  fs::remove_all(dir);
}

#else

TEST(FrameWriter, NeedsTheRenderer) { LOOPSIM_REQUIRE_RENDER(); }

#endif

}  // namespace
}  // namespace loopsim
