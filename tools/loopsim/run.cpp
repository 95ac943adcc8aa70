// loopsim run SCENE.yaml [--out DIR] [--set key=value]... [--quiet]
// Simulates a scene and writes the CSVs it asks for, summary.json, and a copy of the scene into DIR.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "frames.hpp"
#include "io/csv_outputs.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/simulation.hpp"
#include "solver/mobility.hpp"

namespace loopsim::cli {

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string scene;
  std::string out;
  std::vector<std::string> sets;
  bool quiet = false;
  bool video = false;
  std::vector<std::string> package_path;
};

std::string sci(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

int run(const Options& o) {
  Diagnostics diag;
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Model> model;
  std::unique_ptr<Simulation> sim;
  State state;
  try {
    scene = std::make_unique<Scene>(parse_scene_file(o.scene, o.sets));
    model = std::make_unique<Model>(load_model(scene->model, UrdfOptions{o.package_path, false, true}, diag));
    for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";
    sim = std::make_unique<Simulation>(*model, *scene);
    state = sim->initial_state();
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  }
  const fs::path dir = o.out.empty() ? fs::path("out") / scene->name : fs::path(o.out);
  std::vector<std::unique_ptr<OutputSink>> sinks;
  try {
    fs::create_directories(dir);
    write_scene_copy(o.scene, *scene, (dir / "scene.yaml").string());
    const OutputSettings& out = scene->outputs;
    if (out.all_bodies || !out.bodies.empty()) sinks.push_back(std::make_unique<BodiesCsv>(*model, out, (dir / "bodies.csv").string()));
    if (out.all_joints || !out.joints.empty()) sinks.push_back(std::make_unique<JointsCsv>(*model, out, (dir / "joints.csv").string()));
    if (!out.points.empty()) sinks.push_back(std::make_unique<PointsCsv>(*model, out, (dir / "points.csv").string()));
  } catch (const std::exception& e) {
    std::cerr << "loopsim: error: " << e.what() << "\n";
    return kExitFailed;
  }
  // Rendering is an effect: without render.enabled no GL context is created at all.
  std::unique_ptr<FrameWriter> frames;
  if (scene->render.enabled) {
    try {
      const render::FrameSettings fs_settings = render::frame_settings(scene->render, scene->file);
      frames = std::make_unique<FrameWriter>(*model, fs_settings, dir);
      sinks.push_back(std::make_unique<FrameSink>(*model, *frames, fs_settings.fps, fs_settings.overlay_channel));
    } catch (const InputError& e) {
      std::cerr << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "loopsim: error: " << e.what() << "\n";
      return kExitFailed;
    }
  }
  std::vector<OutputSink*> raw;
  for (auto& s : sinks) raw.push_back(s.get());

  const bool tty = !o.quiet && ::isatty(2);
  const double T = scene->duration;
  auto progress = [&](double t, double wall) {
    const double rtf = wall > 0 ? t / wall : 0.0;
    const double eta = rtf > 0 ? (T - t) / rtf : 0.0;
    std::fprintf(stderr, "\r  t = %8.4f s / %g s   real-time factor %7.3g   ETA %6.1f s ", t, T, rtf, eta);
  };
  const int rank = constraint_rank(*model, state.q, MobilityOptions{}.rank_tolerance);
  RunResult r;
  std::string frames_note;
  try {
    r = sim->run(state, raw, tty ? std::function<void(double, double)>(progress) : nullptr);
    if (frames) {
      frames->finish();
      frames_note = std::to_string(frames->frames()) + " frames in " + frames->folder().string() + "/";
      if (o.video) frames_note += "; " + write_video(dir, render::frame_settings(scene->render, scene->file).fps);
    }
  } catch (const std::exception& e) {
    r.ok = false;
    r.failure = std::string("rendering failed: ") + e.what();
  }
  if (tty) std::fprintf(stderr, "\r%80s\r", "");
  const RunStats& st = r.stats;

  nlohmann::ordered_json j;
  j["status"] = r.ok ? "ok" : "failed";
  if (!r.ok) j["failure"] = r.failure;
  j["scene"] = o.scene;
  j["model"] = scene->model;
  j["method"] = scene->solver.method;
  j["integrator"] = scene->solver.integrator;
  j["linear_solver"] = scene->solver.linear;
  j["tolerance"] = scene->solver.tolerance;
  j["step"] = scene->solver.step;
  j["projection_tolerance"] = scene->solver.projection_tolerance;
  j["overrides"] = o.sets;
  j["t_end"] = r.t_end;
  j["duration"] = T;
  j["wall_time_s"] = st.wall_time_s;
  j["cpu_time_s"] = st.cpu_time_s;
  j["steps"] = st.steps;
  j["rejected_steps"] = st.rejected_steps;
  j["rhs_evaluations"] = st.rhs_evaluations;
  j["factorizations"] = st.factorizations;
  j["projection_iterations"] = st.projection_iterations;
  j["position_iterations"] = st.position_iterations;
  j["velocity_iterations"] = st.velocity_iterations;
  j["projection_stalls"] = st.projection_stalls;
  j["jacobian_evaluations"] = st.jacobian_evaluations;
  j["newton_iterations"] = st.newton_iterations;
  j["max_position_violation"] = st.max_position_violation;
  j["max_velocity_violation"] = st.max_velocity_violation;
  if (st.energy_tracked) {
    j["energy_initial"] = st.energy_initial;
    j["energy_final"] = st.energy_final;
    j["max_energy_drift"] = st.max_energy_drift;
  }
  j["ngc"] = model->ngc();
  j["ncn"] = model->ncn();
  j["dof"] = model->ngc() - rank;
  std::ofstream(dir / "summary.json") << j.dump(2) << "\n";

  if (!o.quiet) {
    std::ostringstream rep;
    rep << "loopsim run " << o.scene << ": " << (r.ok ? "finished" : "FAILED") << " at t = " << r.t_end << " s of " << T
        << " s (" << scene->solver.method << ", " << scene->solver.integrator << ", tolerance " << sci(scene->solver.tolerance) << ").\n"
        << "  cost: " << sci(st.wall_time_s) << " s wall, " << sci(st.cpu_time_s) << " s CPU; " << st.steps << " steps ("
        << st.rejected_steps << " rejected), " << st.rhs_evaluations << " evaluations, " << st.factorizations
        << " factorizations, " << st.projection_iterations << " projection iterations (" << st.position_iterations
        << " position, " << st.velocity_iterations << " velocity"
        << (st.projection_stalls ? ", " + std::to_string(st.projection_stalls) + " stalled within the stall factor" : std::string()) << ").\n"
        << "  accuracy: max constraint violation pi = " << sci(st.max_position_violation) << " (positions), "
        << sci(st.max_velocity_violation) << " (velocities)";
    if (st.energy_tracked)
      rep << "; energy " << st.energy_initial << " J -> " << st.energy_final << " J, max drift " << sci(st.max_energy_drift) << " J";
    rep << ".\n  outputs in " << dir.string() << "/";
    if (!frames_note.empty()) rep << "; " << frames_note;
    rep << "\n";
    std::cout << rep.str();
  }
  if (!r.ok) {
    std::cerr << o.scene << ": error: the simulation failed at " << r.failure << "\n";
    return kExitFailed;
  }
  return kExitOk;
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
