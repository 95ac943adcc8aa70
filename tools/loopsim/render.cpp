// loopsim render DIR [--width W] [--height H] [--fps F] [--video]
// Re-renders the frames of a finished run from DIR/bodies.csv and the scene copy DIR/scene.yaml,
// without simulating again: another camera, resolution or frame rate (edit the copy's render block
// or use the options). Poses between rows: positions linear, orientations slerp. A loopsim built
// without the renderer reads the same options and says so in one line (exit 2).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "io/csv_outputs.hpp"
#include "io/files.hpp"
#include "app/rendering.hpp"
#include "app/run_summary.hpp"
#include "stop_signals.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#if LOOPSIM_WITH_RENDER
#include "app/frame_writer.hpp"
#endif

namespace loopsim::cli {

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string dir;
  int width = 0, height = 0;
  double fps = 0;
  bool video = false;
  std::vector<std::string> package_path;
};

#if !LOOPSIM_WITH_RENDER
int run(const Options& o) {
  std::cerr << SourceLocation{o.dir, 0}.prefix() << ": error: " << kRenderNotBuilt << "\n";
  return kExitBadInput;
}
#else
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

Table read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError({path.string(), 0}, "no such file (the scene must write bodies: all)");
  Table t;
  std::string line;
  std::getline(in, line);
  t.columns = csv_split(line);  // RFC 4180: names with commas or quotes are quoted
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) row.push_back(std::strtod(c.c_str(), nullptr));
    if (row.size() != t.columns.size()) throw InputError({path.string(), n}, "row has " + std::to_string(row.size()) + " values for " + std::to_string(t.columns.size()) + " columns");
    t.rows.push_back(std::move(row));
  }
  if (t.rows.empty()) throw InputError({path.string(), 1}, "no rows");
  return t;
}

int run(const Options& o) {
  const fs::path dir(o.dir);
  std::vector<std::string> sets;
  try {
    if (const auto s = read_run_summary(dir); s && s->overrides) sets = *s->overrides;
  } catch (const std::exception&) {
    // No usable summary: render with the scene copy as it is.
  }
  if (o.width) sets.push_back("render.width=" + std::to_string(o.width));
  if (o.height) sets.push_back("render.height=" + std::to_string(o.height));
  if (o.fps > 0) sets.push_back("render.fps=" + std::to_string(o.fps));
  try {
    const Scene scene = parse_scene_file((dir / "scene.yaml").string(), sets);
    Diagnostics diag;
    const Model model = load_model(scene.model, scene_model_options(scene, o.package_path), diag);
    const render::FrameSettings settings = render::frame_settings(scene.render);
    const Table bodies = read_csv(dir / "bodies.csv");
    // Columns of each link (x, y, z, qw, qx, qy, qz), or -1 for ground links (poses from the model).
    std::vector<int> col(model.links.size(), -1);
    for (size_t l = 0; l < model.links.size(); ++l) {
      for (size_t c = 0; c < bodies.columns.size(); ++c)
        if (bodies.columns[c] == model.links[l].name + ".x") col[l] = static_cast<int>(c);
      if (col[l] < 0 && model.links[l].body != kGround && !model.links[l].visuals.empty())
        throw InputError({(dir / "bodies.csv").string(), 1}, "no columns for link '" + model.links[l].name + "' (the scene must write bodies: all)");
    }
    // Optional overlay channel from joints.csv.
    Table joints;
    int channel_col = -1;
    if (!settings.overlay_channel.empty() && fs::exists(dir / "joints.csv")) {
      joints = read_csv(dir / "joints.csv");
      for (size_t c = 0; c < joints.columns.size(); ++c)
        if (joints.columns[c] == settings.overlay_channel) channel_col = static_cast<int>(c);
    }
    const double frames = bodies.rows.back()[0] * settings.fps + 1;  // bounded as in loopsim run
    if (!(frames <= scene.limits.max_frames))
      throw InputError(o.fps > 0 ? SourceLocation{"--fps", 0} : scene.render.where, "render.fps = " + std::to_string(settings.fps) + " over " + std::to_string(bodies.rows.back()[0]) +
                                               " s implies " + std::to_string(frames) + " frames, above limits.max_frames = " +
                                               std::to_string(scene.limits.max_frames));
    FolderLock lock;  // the run that wrote DIR, or another render, may still be writing it
    if (!lock.lock(dir.string()))
      throw InputError({dir.string(), 0}, "the folder is in use by another loopsim run or render (it holds " +
                                              (dir / ".loopsim.lock").string() + "); wait for it to end");
    FrameWriter writer(model, settings, dir);
    const double t_end = bodies.rows.back()[0];
    install_stop_handlers();
    size_t k = 0;
    for (long f = 0;; ++f) {
      const double t = f / settings.fps;
      if (t > t_end * (1 + 1e-12)) break;
      if (const int signo = stop_signal()) {  // every frame written is whole (renamed when complete)
        writer.finish();
        std::cerr << SourceLocation{o.dir, 0}.prefix() << ": error: interrupted by " << stop_signal_name(signo) << " after "
                  << writer.frames() << " of " << static_cast<long>(frames) << " frames; those and their index.csv are in "
                  << writer.folder().string() << "/\n";
        return 128 + signo;
      }
      while (k + 2 < bodies.rows.size() && bodies.rows[k + 1][0] < t) ++k;
      const auto& a = bodies.rows[k];
      const auto& b = bodies.rows[std::min(k + 1, bodies.rows.size() - 1)];
      const double s = b[0] > a[0] ? std::clamp((t - a[0]) / (b[0] - a[0]), 0.0, 1.0) : 0.0;
      std::vector<Transform> X(model.links.size());
      for (size_t l = 0; l < model.links.size(); ++l) {
        if (col[l] < 0) {
          X[l] = model.links[l].X_BL;  // ground links: their world pose
          continue;
        }
        const int c = col[l];
        const Vec3 pa(a[c], a[c + 1], a[c + 2]), pb(b[c], b[c + 1], b[c + 2]);
        const Quat qa(a[c + 3], a[c + 4], a[c + 5], a[c + 6]), qb(b[c + 3], b[c + 4], b[c + 5], b[c + 6]);
        X[l] = {qa.slerp(s, qb).normalized().toRotationMatrix(), (1 - s) * pa + s * pb};
      }
      double channel = std::numeric_limits<double>::quiet_NaN();
      if (channel_col >= 0) {
        size_t m = 0;
        while (m + 2 < joints.rows.size() && joints.rows[m + 1][0] < t) ++m;
        const auto& ja = joints.rows[m];
        const auto& jb = joints.rows[std::min(m + 1, joints.rows.size() - 1)];
        const double u = jb[0] > ja[0] ? std::clamp((t - ja[0]) / (jb[0] - ja[0]), 0.0, 1.0) : 0.0;
        channel = (1 - u) * ja[channel_col] + u * jb[channel_col];
      }
      writer.frame(t, X, channel);
    }
    writer.finish();
    std::cout << "loopsim render " << o.dir << ": " << writer.frames() << " frames (" << settings.options.width << "x"
              << settings.options.height << ", " << settings.fps << " fps) in " << writer.folder().string() << "/\n";
    if (o.video) std::cout << "  " << write_video(dir, settings.fps) << "\n";
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << SourceLocation{o.dir, 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
    return kExitFailed;
  }
  return kExitOk;
}
#endif

}  // namespace

std::function<int()> add_render(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("render", "Re-render the frames of a finished run from its bodies.csv, without simulating");
  cmd->add_option("dir", opts->dir, "Output folder of loopsim run (holds scene.yaml and bodies.csv)")->required();
  cmd->add_option("--width", opts->width, "Frame width in pixels");
  cmd->add_option("--height", opts->height, "Frame height in pixels");
  cmd->add_option("--fps", opts->fps, "Frames per second of simulated time");
  cmd->add_option("--package-path", opts->package_path, "Folder searched for package:// meshes (repeatable; also $LOOPSIM_PACKAGE_PATH)");
  cmd->add_flag("--video", opts->video, "With ffmpeg on the PATH, also write DIR/video.mp4");
  return [opts] { return run(*opts); };
}

}  // namespace loopsim::cli
