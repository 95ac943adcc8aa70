// loopsim run SCENE.yaml [--out DIR] [--set key=value]... [--quiet]
// Simulates a scene and writes the CSVs it asks for, summary.json, and a copy of the scene into DIR.
// The run itself is app/run_scene; this file is its command line: the options, the progress line,
// the SIGINT/SIGTERM handlers, what is printed, and the exit code.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "app/run_scene.hpp"
#include "commands.hpp"
#include "stop_signals.hpp"

namespace loopsim::cli {

namespace {

struct Options {
  std::string scene;
  std::string out;
  std::vector<std::string> sets;
  bool quiet = false;
  bool video = false;
  std::vector<std::string> package_path;
};

int run(const Options& o) {
  RunRequest req;
  req.scene = o.scene;
  req.sets = o.sets;
  req.out = o.out;
  req.package_path = o.package_path;
  req.video = o.video;
  req.stop = &stop_signal_flag();
  req.on_warning = [](const std::string& w) { std::cerr << w << "\n"; };
  req.on_folder_claimed = [] { install_stop_handlers(); };
  const bool tty = !o.quiet && ::isatty(2);
  if (tty)
    req.progress = [](double t, double T, double wall) {
      const double rtf = wall > 0 ? t / wall : 0.0;
      const double eta = rtf > 0 ? (T - t) / rtf : 0.0;
      std::fprintf(stderr, "\r  t = %8.4f s / %g s   real-time factor %7.3g   ETA %6.1f s ", t, T, rtf, eta);
    };

  const RunOutcome r = run_scene(req);

  if (tty && r.simulated) std::fprintf(stderr, "\r%80s\r", "");
  if (!o.quiet && !r.report.empty()) std::cout << r.report;
  if (!r.error.empty()) std::cerr << r.error << "\n";
  switch (r.exit) {
    case RunExit::Ok: return kExitOk;
    case RunExit::BadInput: return kExitBadInput;
    case RunExit::Interrupted: return 128 + (r.stop_signal ? r.stop_signal : SIGINT);
    case RunExit::Failed: break;
  }
  return kExitFailed;
}

}  // namespace

std::function<int()> add_run(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("run", "Simulate a scene (YAML): CSV trajectories, summary.json and a report");
  cmd->add_option("scene", opts->scene, "Scene file (YAML)")->required();
  cmd->add_option("--out", opts->out, "Output folder (default out/<scene name>)");
  cmd->add_option("--set", opts->sets, "Override a scene value, e.g. --set solver.tolerance=1e-6 (repeatable)");
  cmd->add_flag("--quiet", opts->quiet, "No progress line and no report");
  cmd->add_option("--package-path", opts->package_path, "Folder searched for package:// meshes (repeatable; also $LOOPSIM_PACKAGE_PATH)");
  cmd->add_flag("--video", opts->video, "With render.enabled and ffmpeg on the PATH, also write DIR/video.mp4");
  return [opts] { return run(*opts); };
}

}  // namespace loopsim::cli
