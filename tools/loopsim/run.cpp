// loopsim run SCENE.yaml [--out DIR] [--set key=value]... [--quiet]
// Simulates a scene and writes the CSVs it asks for, summary.json, and a copy of the scene into DIR.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "dynamics/iso7401.hpp"
#include "app/frame_writer.hpp"
#include "stop_signals.hpp"
#include "io/csv_outputs.hpp"
#include "io/files.hpp"
#include "io/reference_error.hpp"
#include "render/plot.hpp"
#include "sim/reactions.hpp"
#include "sim/vehicle_channels.hpp"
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

// NaN as JSON null.
nlohmann::ordered_json number_or_null(double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); }

// ISO 7401 step-steer metrics of the channels, measured from 50 % of the steering input.
struct StepSteerReport {
  std::vector<std::pair<std::string, StepResponseMetrics>> channels;
};

StepSteerReport step_steer_metrics(const VehicleChannels& ch) {
  StepSteerReport r;
  const auto t = ch.column("t"), input = ch.column("handwheel_deg");
  for (const char* name : {"yaw_rate_deg_s", "lateral_acceleration_m_s2", "roll_deg", "sideslip_deg"})
    r.channels.emplace_back(name, step_response_metrics(t, input, ch.column(name)));
  return r;
}

// plots/<scene>.png: roll angle, yaw rate and lateral acceleration over time (the paper's Fig. 4).
void plot_vehicle(const VehicleChannels& ch, const std::string& title, const fs::path& path) {
  render::Figure f;
  f.title = title;
  f.width = 1000;
  const auto t = ch.column("t");
  auto title_of = [](const std::string& name) {
    return name == "roll_deg" ? "chassis roll angle" : name == "yaw_rate_deg_s" ? "yaw rate" : "lateral acceleration at the chassis COM";
  };
  auto panel = [&](const std::string& name, const std::string& label) {
    render::Panel p;
    p.title = title_of(name);
    p.x.label = "time [s]";
    p.y.label = label;
    p.legend = false;
    p.series.push_back({name, t, ch.column(name)});
    f.panels.push_back(p);
  };
  panel("roll_deg", "[deg] (+ right side down)");
  panel("yaw_rate_deg_s", "[deg/s] (+ left)");
  panel("lateral_acceleration_m_s2", "[m/s^2] (+ left)");
  fs::create_directories(path.parent_path());
  render::write_figure_png(path.string(), f);
}

int run(const Options& o) {
  Diagnostics diag;
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Model> model;
  std::unique_ptr<Simulation> sim;
  State state;
  std::vector<AppliedOverride> applied_overrides;
  try {
    scene = std::make_unique<Scene>(parse_scene_file(o.scene, o.sets));
    UrdfOptions model_options = scene_model_options(*scene, o.package_path);
    model_options.applied = &applied_overrides;
    model = std::make_unique<Model>(load_model(scene->model, model_options, diag));
    for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";
    diag.warnings.clear();  // printed
    sim = std::make_unique<Simulation>(*model, *scene);
    if (scene->render.enabled) {
      // The frames a scene implies are bounded like its steps and rows (scene.hpp, LimitSettings).
      const double fps = render::frame_settings(scene->render, scene->file).fps;
      const double frames = scene->duration * fps + 1;
      if (!(frames <= scene->limits.max_frames)) {
        std::ostringstream m;
        m.precision(3);
        m << "render.fps = " << fps << " over duration " << scene->duration << " s implies " << frames
          << " frames, above limits.max_frames = " << scene->limits.max_frames << " (raise it, e.g. --set limits.max_frames="
          << std::ceil(frames) << ", if the run really needs them)";
        throw InputError(scene->render.where, m.str());
      }
    }
    state = sim->initial_state();
  } catch (const InputError& e) {
    for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";  // the model's, before its error
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  }
  const fs::path dir = o.out.empty() ? fs::path("out") / scene->name : fs::path(o.out);
  // One run per folder: a second run on it would interleave its files with ours.
  FolderLock lock;
  try {
    if (!lock.lock(dir.string())) {
      std::cerr << SourceLocation{dir.string(), 0}.prefix()
                << ": error: the output folder is in use by another loopsim run (it holds " << (dir / ".loopsim.lock").string()
                << "); wait for it to end or choose another --out\n";
      return kExitBadInput;
    }
  } catch (const OutputError& e) {
    std::cerr << SourceLocation{dir.string(), 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
    return kExitFailed;
  }
  // The folder may hold an earlier run's results: its summary would describe the CSVs about to be
  // rewritten. summary.json says "running" until this run replaces it at the end (so a run killed
  // with SIGKILL is not taken for a finished one), and CSVs this run does not write are removed.
  try {
    nlohmann::ordered_json running;
    running["status"] = "running";
    running["scene"] = o.scene;
    running["pid"] = static_cast<long>(::getpid());
    write_file_atomic((dir / "summary.json").string(), running.dump(2) + "\n");
    const OutputSettings& out = scene->outputs;
    const std::vector<std::pair<const char*, bool>> csvs = {
        {"bodies.csv", out.all_bodies || !out.bodies.empty()}, {"joints.csv", out.all_joints || !out.joints.empty()},
        {"points.csv", !out.points.empty()}, {"reactions.csv", out.all_reactions || !out.reactions.empty()},
        {"channels.csv", out.channels}};
    for (const auto& [name, written] : csvs)
      if (!written) fs::remove(dir / name);
  } catch (const std::exception& e) {
    std::cerr << SourceLocation{(dir / "summary.json").string(), 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
    return kExitFailed;
  }
  install_stop_handlers();
  sim->set_stop_flag(&stop_signal_flag());
  std::vector<std::unique_ptr<OutputSink>> sinks;
  VehicleChannels* channels = nullptr;
  try {
    write_scene_copy(o.scene, *scene, (dir / "scene.yaml").string());
    const OutputSettings& out = scene->outputs;
    if (out.all_bodies || !out.bodies.empty()) sinks.push_back(std::make_unique<BodiesCsv>(*model, out, (dir / "bodies.csv").string()));
    if (out.all_joints || !out.joints.empty()) sinks.push_back(std::make_unique<JointsCsv>(*model, out, (dir / "joints.csv").string()));
    if (!out.points.empty()) sinks.push_back(std::make_unique<PointsCsv>(*model, out, (dir / "points.csv").string()));
    if (out.all_reactions || !out.reactions.empty())
      sinks.push_back(std::make_unique<ReactionsCsv>(*sim, (dir / "reactions.csv").string()));
    if (out.channels) {
      auto ch = std::make_unique<VehicleChannels>(*sim, (dir / "channels.csv").string());
      channels = ch.get();
      sinks.push_back(std::move(ch));
    }
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << SourceLocation{o.scene, 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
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
      std::cerr << SourceLocation{o.scene, 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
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
  // The settled initial state of a vehicle: ride height and wheel loads (before the run moves it).
  nlohmann::ordered_json initial_report;
  std::string initial_note;
  if (channels) {
    const auto row = channels->evaluate(0.0, state.q, state.v, state.z);
    const auto& cols = VehicleChannels::columns();
    auto at = [&](const std::string& c) { return row[std::find(cols.begin(), cols.end(), c) - cols.begin()]; };
    const ChassisRef cref = make_chassis_ref(*model, *scene, scene->outputs.where, "outputs.channels");
    const double com_height = body_position(state.q, cref.body).z() - scene->tires.road_height;
    const double frame_height = (body_pose(state.q, cref.body) * cref.X_BC).p.z() - scene->tires.road_height;
    initial_report["chassis_com_height_m"] = com_height;
    initial_report["chassis_frame_height_m"] = frame_height;
    std::ostringstream n;
    n.precision(5);
    n << "  initial state" << (sim->equilibrium() ? " (static equilibrium, " + std::to_string(sim->equilibrium()->iterations) + " Newton steps)" : std::string())
      << ": chassis COM " << com_height << " m and chassis frame " << frame_height << " m above the road; wheel loads";
    for (const char* w : {"fl", "fr", "rl", "rr"}) {
      const double fz = at(std::string("fz_") + w + "_n");
      initial_report[std::string("fz_") + w + "_n"] = fz;
      n << " " << w << " " << std::llround(fz) << " N";
    }
    if (sim->equilibrium()) {
      initial_report["equilibrium_iterations"] = sim->equilibrium()->iterations;
      initial_report["equilibrium_force_residual_n"] = sim->equilibrium()->force_residual;
    }
    initial_note = n.str() + ".\n";
  }
  // Mechanical energy (kinetic + the potentials of the active effects) at the start, reported
  // for every run; its conservation is checked only when the active effects are conservative.
  const double energy_start = sim->energy(state);
  RunResult r;
  std::string frames_note;
  try {
    r = sim->run(state, raw, tty ? std::function<void(double, double)>(progress) : nullptr);
  } catch (const std::exception& e) {
    r.ok = false;
    r.failure = std::string("rendering failed: ") + e.what();
  }
  // Every file closed and checked: a run whose data did not reach the disk is not a success.
  // Outputs lost after the step loop (a close, the frames, the plot, summary.json); r.output_failed
  // says the loop itself stopped at a write.
  std::string output_failure;
  auto lost = [&](const std::string& why) {
    if (output_failure.empty()) output_failure = why;
  };
  auto outputs_lost = [&] { return r.output_failed || !output_failure.empty(); };
  auto set_status = [&](nlohmann::ordered_json& js) {
    const bool interrupted = r.interrupted && !outputs_lost();
    js["status"] = r.ok && !outputs_lost() ? "ok" : interrupted ? "interrupted" : "failed";
    if (js["status"] == "failed")
      js["failure"] = output_failure.empty() ? r.failure
                      : r.ok || r.interrupted ? output_failure
                                              : r.failure + "; " + output_failure;
  };
  for (auto& sink : sinks) {
    try {
      sink->close();
    } catch (const std::exception& e) {
      lost(e.what());
    }
  }
  if (frames) {
    try {
      frames->finish();
      frames_note = std::to_string(frames->frames()) + " frames in " + frames->folder().string() + "/";
      if (o.video && r.ok) frames_note += "; " + write_video(dir, render::frame_settings(scene->render, scene->file).fps);
    } catch (const std::exception& e) {
      lost(e.what());
    }
  }
  if (tty) std::fprintf(stderr, "\r%80s\r", "");
  const RunStats& st = r.stats;

  nlohmann::ordered_json j;
  const int stop_signo = stop_signal();
  const char* signal_name = stop_signal_name(stop_signo);
  set_status(j);
  if (r.interrupted) j["interrupted_by"] = signal_name;
  j["scene"] = o.scene;
  j["model"] = scene->model;
  j["method"] = scene->solver.method;
  j["integrator"] = scene->solver.integrator;
  j["linear_solver"] = scene->solver.linear;
  j["tolerance"] = scene->solver.tolerance;
  j["step"] = scene->solver.step;
  j["projection_tolerance"] = scene->solver.projection_tolerance;
  j["overrides"] = o.sets;
  // The model values this run used instead of the file's: key, value, where it was given, and
  // each matched element with its value in the file.
  auto& mo = j["model_overrides"] = nlohmann::ordered_json::array();
  for (const AppliedOverride& a : applied_overrides) {
    nlohmann::ordered_json x;
    x["key"] = "model_overrides." + a.key;
    x["value"] = a.text;
    x["given_at"] = a.where.prefix();
    auto& el = x["elements"] = nlohmann::ordered_json::array();
    for (size_t i = 0; i < a.names.size(); ++i)
      el.push_back({{"name", a.names[i]}, {"file_value", a.previous[i].size() == 1 ? nlohmann::ordered_json(a.previous[i][0]) : nlohmann::ordered_json(a.previous[i])}});
    mo.push_back(std::move(x));
  }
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
  j["projections_at_floor"] = st.projections_at_floor;
  j["singular_steps"] = st.singular_steps;
  j["singular_passages"] = st.singular_passages;
  j["max_singular_velocity_violation"] = st.max_singular_velocity_violation;
  j["jacobian_evaluations"] = st.jacobian_evaluations;
  j["newton_iterations"] = st.newton_iterations;
  j["max_position_violation"] = st.max_position_violation;
  j["max_velocity_violation"] = st.max_velocity_violation;
  j["mechanical_energy_initial"] = energy_start;
  j["mechanical_energy_final"] = sim->energy(state);
  j["energy_conserved_by_the_effects"] = st.energy_tracked;
  if (st.energy_tracked) {
    j["energy_initial"] = st.energy_initial;
    j["energy_final"] = st.energy_final;
    j["max_energy_drift"] = st.max_energy_drift;
  }
  j["ngc"] = model->ngc();
  j["ncn"] = model->ncn();
  j["dof"] = model->ngc() - rank;
  std::string vehicle_note;
  if (channels) {
    j["initial_state"] = initial_report;
    if (scene->steering) {
      const StepSteerReport iso = step_steer_metrics(*channels);
      auto& m = j["iso7401"] = nlohmann::ordered_json::object();
      std::ostringstream n;
      n.precision(4);
      n << "  ISO 7401 (from 50 % of the steering input):";
      for (const auto& [name, r] : iso.channels) {
        m[name] = {{"t50_s", number_or_null(r.t50)},
                   {"steady_state", number_or_null(r.steady_state)},
                   {"response_time_s", number_or_null(r.response_time)},
                   {"peak_value", number_or_null(r.peak_value)},
                   {"peak_time_s", number_or_null(r.peak_time)},
                   {"overshoot", number_or_null(r.overshoot)},
                   {"settled", r.settled}};
        if (!r.note.empty()) m[name]["note"] = r.note;
        n << "\n    " << name << ": steady " << r.steady_state << ", response time " << r.response_time << " s, peak "
          << r.peak_value << " at " << r.peak_time << " s, overshoot " << 100.0 * r.overshoot << " %"
          << (r.settled ? "" : " (not settled: " + r.note + ")");
      }
      vehicle_note = n.str() + "\n";
    }
    try {
      const fs::path plot = dir / "plots" / (scene->name + ".png");
      plot_vehicle(*channels, scene->name + ": " + (r.ok ? "" : "FAILED, ") + scene->solver.method + ", " + scene->solver.integrator, plot);
      vehicle_note += "  plot: " + plot.string() + "\n";
    } catch (const std::exception& e) {
      vehicle_note += std::string("  plot not written: ") + e.what() + "\n";
      lost(std::string("the plot was not written: ") + e.what());
    }
  }
  // The scene's reference block: the largest deviation of the outputs from the published or
  // closed-form values (the CSV rows are flushed as written, so they are complete here).
  std::string reference_note, reference_failure;
  if (scene->reference && r.ok && !outputs_lost()) {
    try {
      const ReferenceError e = compare_with_reference(*scene->reference, dir.string());
      auto& re = j["reference_error"] = nlohmann::ordered_json::object();
      re["max_abs"] = number_or_null(e.max_abs);
      re["worst_column"] = e.worst_column;
      re["worst_t"] = number_or_null(e.worst_t);
      re["source"] = e.source;
      re["output"] = e.output;
      re["rows"] = e.rows;
      re["columns"] = e.columns;
      auto& pc = re["per_column"] = nlohmann::ordered_json::array();
      for (const ColumnError& c : e.per_column)
        pc.push_back({{"column", c.column}, {"max_abs", number_or_null(c.max_abs)}, {"worst_t", number_or_null(c.worst_t)},
                      {"reference_range", c.reference_range}});
      if (!scene->reference->file.empty()) re["file"] = fs::absolute(scene->reference->file).lexically_normal().string();
      reference_note = "  reference: max abs error " + sci(e.max_abs) + " (" + e.worst_column + " at t = " + sci(e.worst_t) + " s; " +
                       std::to_string(e.rows) + " rows x " + std::to_string(e.columns) + " columns of " + e.output + ".csv) against " +
                       e.source + ".\n";
    } catch (const InputError& e) {
      // Reported at the scene's reference block, which is what has to change.
      reference_failure = InputError(scene->reference->where, e.message() + " (" + e.where().prefix() + ")").what();
      j["reference_error"] = {{"failure", reference_failure}};
    }
  }
  // summary.json through a temp file and a rename: it is whole, or the previous one, never a part.
  set_status(j);
  try {
    write_file_atomic((dir / "summary.json").string(), j.dump(2) + "\n");
  } catch (const OutputError& e) {
    lost(e.what());
  }
  if (!reference_failure.empty() && r.ok && !outputs_lost()) {
    std::cerr << reference_failure << "\n";  // bad input: one line, nothing on stdout
    return kExitBadInput;
  }

  if (!o.quiet) {
    std::ostringstream rep;
    rep << "loopsim run " << o.scene << ": " << (r.ok && !outputs_lost() ? "finished" : r.interrupted && !outputs_lost() ? "INTERRUPTED" : "FAILED") << " at t = " << r.t_end << " s of " << T
        << " s (" << scene->solver.method << ", " << scene->solver.integrator << ", tolerance " << sci(scene->solver.tolerance) << ").\n"
        << "  cost: " << sci(st.wall_time_s) << " s wall, " << sci(st.cpu_time_s) << " s CPU; " << st.steps << " steps ("
        << st.rejected_steps << " rejected), " << st.rhs_evaluations << " evaluations, " << st.factorizations
        << " factorizations, " << st.projection_iterations << " projection iterations (" << st.position_iterations
        << " position, " << st.velocity_iterations << " velocity"
        << (st.projections_at_floor ? ", " + std::to_string(st.projections_at_floor) + " ended at the rounding floor" : std::string()) << ").\n"
        << "  accuracy: max constraint violation pi = " << sci(st.max_position_violation) << " (positions), "
        << sci(st.max_velocity_violation) << " (velocities)";
    if (st.singular_passages)
      rep << "; " << st.singular_passages << " singular passage" << (st.singular_passages == 1 ? "" : "s") << " ("
          << st.singular_steps << " steps with rows released as dependent, worst velocity pi there "
          << sci(st.max_singular_velocity_violation) << ")";
    if (st.energy_tracked)
      rep << "; energy " << st.energy_initial << " J -> " << st.energy_final << " J, max drift " << sci(st.max_energy_drift) << " J";
    else
      rep << "; mechanical energy " << sci(energy_start) << " J -> " << sci(sim->energy(state))
          << " J (not conserved: the active effects do work)";
    rep << ".\n" << initial_note << vehicle_note << reference_note << "  outputs in " << dir.string() << "/";
    if (!frames_note.empty()) rep << "; " << frames_note;
    rep << "\n";
    std::cout << rep.str();
  }
  const std::string at = SourceLocation{o.scene, 0}.prefix();
  if (outputs_lost()) {
    std::cerr << at << ": error: outputs lost: " << SourceLocation::one_line(r.output_failed ? r.failure : output_failure) << "\n";
    return kExitFailed;
  }
  if (r.interrupted) {
    std::cerr << at << ": error: interrupted by " << signal_name << " at t = " << r.t_end << " s of " << T
              << " s; the rows up to there and summary.json (status \"interrupted\") are in " << dir.string() << "/\n";
    return 128 + (stop_signo ? stop_signo : SIGINT);
  }
  if (!r.ok) {
    std::cerr << at << ": error: the simulation failed at " << SourceLocation::one_line(r.failure) << "\n";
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
