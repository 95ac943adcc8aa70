// run_scene (run_scene.hpp): load, claim the folder, open the sinks, simulate, close, then the
// vehicle figures, the reference comparison and summary.json, and the report.
#include "app/run_scene.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "app/rendering.hpp"
#include "io/csv_outputs.hpp"
#include "io/files.hpp"
#include "io/reference_error.hpp"
#include "parse/scene_yaml.hpp"
#include "render/plot.hpp"
#include "sim/reactions.hpp"
#include "sim/simulation.hpp"
#include "solver/mobility.hpp"
#include "vehicle/iso7401.hpp"
#include "vehicle/vehicle_channels.hpp"
#if LOOPSIM_WITH_RENDER
#include "app/frame_writer.hpp"
#endif

namespace loopsim {

namespace {

namespace fs = std::filesystem;

std::string sci(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

// ISO 7401 step-steer metrics of the channels, measured from 50 % of the steering input.
std::vector<std::pair<std::string, StepResponseMetrics>> step_steer_metrics(const VehicleChannels& ch) {
  std::vector<std::pair<std::string, StepResponseMetrics>> r;
  const auto t = ch.column("t"), input = ch.column("handwheel_deg");
  for (const char* name : {"yaw_rate_deg_s", "lateral_acceleration_m_s2", "roll_deg", "sideslip_deg"})
    r.emplace_back(name, step_response_metrics(t, input, ch.column(name)));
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

std::string error_at(const std::string& file, const std::string& what) {
  return SourceLocation{file, 0}.prefix() + ": error: " + SourceLocation::one_line(what);
}

}  // namespace

RunOutcome run_scene(const RunRequest& o) {
  RunOutcome out;
  auto bad_input = [&](const std::string& line) {
    out.exit = RunExit::BadInput;
    out.error = line;
    return out;
  };
  auto failed = [&](const std::string& line) {
    out.exit = RunExit::Failed;
    out.error = line;
    return out;
  };
  Diagnostics diag;
  auto report_warnings = [&] {
    for (const auto& w : diag.warnings) {
      out.warnings.push_back(w.str());
      if (o.on_warning) o.on_warning(w.str());
    }
    diag.warnings.clear();
  };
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
    report_warnings();
    sim = std::make_unique<Simulation>(*model, *scene);
    if (scene->render.enabled) {
#if LOOPSIM_WITH_RENDER
      // The frames a scene implies are bounded like its steps and rows (scene.hpp, LimitSettings).
      const double fps = scene->render.fps;
      const double frames = scene->duration * fps + 1;
      if (!(frames <= scene->limits.max_frames)) {
        std::ostringstream m;
        m.precision(3);
        m << "render.fps = " << fps << " over duration " << scene->duration << " s implies " << frames
          << " frames, above limits.max_frames = " << scene->limits.max_frames << " (raise it, e.g. --set limits.max_frames="
          << std::ceil(frames) << ", if the run really needs them)";
        throw InputError(scene->render.where, m.str());
      }
#else
      throw InputError(scene->render.where.file.empty() ? SourceLocation{scene->file, 0} : scene->render.where, kRenderNotBuilt);
#endif
    }
    state = sim->initial_state();
  } catch (const InputError& e) {
    report_warnings();  // the model's, before its error
    return bad_input(e.what());
  }
  const fs::path dir = o.out.empty() ? fs::path("out") / scene->name : fs::path(o.out);
  out.dir = dir;
  // One run per folder: a second run on it would interleave its files with ours.
  FolderLock lock;
  try {
    if (!lock.lock(dir.string()))
      return bad_input(SourceLocation{dir.string(), 0}.prefix() +
                       ": error: the output folder is in use by another loopsim run (it holds " + (dir / ".loopsim.lock").string() +
                       "); wait for it to end or choose another --out");
  } catch (const OutputError& e) {
    return failed(error_at(dir.string(), e.what()));
  }
  // The folder may hold an earlier run's results: its summary would describe the CSVs about to be
  // rewritten. summary.json says "running" until this run replaces it at the end (so a run killed
  // with SIGKILL is not taken for a finished one), and CSVs this run does not write are removed.
  try {
    RunSummary running;
    running.status = "running";
    running.scene = o.scene;
    running.pid = static_cast<long>(::getpid());
    write_file_atomic((dir / "summary.json").string(), run_summary_text(running));
    const OutputSettings& outs = scene->outputs;
    const std::vector<std::pair<const char*, bool>> csvs = {
        {"bodies.csv", outs.all_bodies || !outs.bodies.empty()}, {"joints.csv", outs.all_joints || !outs.joints.empty()},
        {"points.csv", !outs.points.empty()}, {"reactions.csv", outs.all_reactions || !outs.reactions.empty()},
        {"channels.csv", outs.channels}};
    for (const auto& [name, written] : csvs)
      if (!written) fs::remove(dir / name);
  } catch (const std::exception& e) {
    return failed(error_at((dir / "summary.json").string(), e.what()));
  }
  if (o.on_folder_claimed) o.on_folder_claimed();
  sim->set_stop_flag(o.stop);
  std::vector<std::unique_ptr<OutputSink>> sinks;
  VehicleChannels* channels = nullptr;
  try {
    write_scene_copy(o.scene, *scene, (dir / "scene.yaml").string());
    const OutputSettings& outs = scene->outputs;
    if (outs.all_bodies || !outs.bodies.empty()) sinks.push_back(std::make_unique<BodiesCsv>(*model, outs, (dir / "bodies.csv").string()));
    if (outs.all_joints || !outs.joints.empty()) sinks.push_back(std::make_unique<JointsCsv>(*model, outs, (dir / "joints.csv").string()));
    if (!outs.points.empty()) sinks.push_back(std::make_unique<PointsCsv>(*model, outs, (dir / "points.csv").string()));
    if (outs.all_reactions || !outs.reactions.empty())
      sinks.push_back(std::make_unique<ReactionsCsv>(*sim, (dir / "reactions.csv").string()));
    if (outs.channels) {
      auto ch = std::make_unique<VehicleChannels>(*sim, (dir / "channels.csv").string());
      channels = ch.get();
      sinks.push_back(std::move(ch));
    }
  } catch (const InputError& e) {
    return bad_input(e.what());
  } catch (const std::exception& e) {
    return failed(error_at(o.scene, e.what()));
  }
  // Rendering is an effect: without render.enabled no GL context is created at all (and a build
  // without the renderer refused render.enabled above).
#if LOOPSIM_WITH_RENDER
  std::unique_ptr<FrameWriter> frames;
  if (scene->render.enabled) {
    try {
      const render::FrameSettings fs_settings = render::frame_settings(scene->render);
      frames = std::make_unique<FrameWriter>(*model, fs_settings, dir);
      sinks.push_back(std::make_unique<FrameSink>(*model, *frames, fs_settings.fps, fs_settings.overlay_channel));
    } catch (const InputError& e) {
      return bad_input(e.what());
    } catch (const std::exception& e) {
      return failed(error_at(o.scene, e.what()));
    }
  }
#endif
  std::vector<OutputSink*> raw;
  for (auto& s : sinks) raw.push_back(s.get());

  const double T = scene->duration;
  std::function<void(double, double)> progress;
  if (o.progress) progress = [&](double t, double wall) { o.progress(t, T, wall); };
  const int rank = constraint_rank(*model, state.q, MobilityOptions{}.rank_tolerance);
  // The settled initial state of a vehicle: ride height and wheel loads (before the run moves it).
  InitialStateRecord initial;
  std::string initial_note;
  if (channels) {
    const auto row = channels->evaluate(0.0, state.q, state.v, state.z);
    const auto& cols = VehicleChannels::columns();
    auto at = [&](const std::string& c) { return row[std::find(cols.begin(), cols.end(), c) - cols.begin()]; };
    const ChassisRef cref = make_chassis_ref(*model, *scene, scene->outputs.where, "outputs.channels");
    const double com_height = body_position(state.q, cref.body).z() - scene->tires.road_height;
    const double frame_height = (body_pose(state.q, cref.body) * cref.X_BC).p.z() - scene->tires.road_height;
    initial.chassis_com_height_m = com_height;
    initial.chassis_frame_height_m = frame_height;
    std::ostringstream n;
    n.precision(5);
    n << "  initial state" << (sim->equilibrium() ? " (static equilibrium, " + std::to_string(sim->equilibrium()->iterations) + " Newton steps)" : std::string())
      << ": chassis COM " << com_height << " m and chassis frame " << frame_height << " m above the road; wheel loads";
    double* loads[] = {&initial.fz_fl_n, &initial.fz_fr_n, &initial.fz_rl_n, &initial.fz_rr_n};
    int k = 0;
    for (const char* w : {"fl", "fr", "rl", "rr"}) {
      const double fz = at(std::string("fz_") + w + "_n");
      *loads[k++] = fz;
      n << " " << w << " " << std::llround(fz) << " N";
    }
    if (sim->equilibrium()) {
      initial.equilibrium = true;
      initial.equilibrium_iterations = sim->equilibrium()->iterations;
      initial.equilibrium_force_residual_n = sim->equilibrium()->force_residual;
    }
    initial_note = n.str() + ".\n";
  }
  // Mechanical energy (kinetic + the potentials of the active effects) at the start, reported
  // for every run; its conservation is checked only when the active effects are conservative.
  const double energy_start = sim->energy(state);
  RunResult r;
  std::string frames_note;
  out.simulated = true;
  bool render_failed = false;  // a sink threw (the frames): not the simulation's failure
  try {
    r = sim->run(state, raw, progress);
  } catch (const std::exception& e) {
    r.ok = false;
    r.failure = std::string("rendering failed: ") + e.what();
    render_failed = true;
  }
  // Every file closed and checked: a run whose data did not reach the disk is not a success.
  // Outputs lost after the step loop (a close, the frames, the plot, summary.json); r.output_failed
  // says the loop itself stopped at a write.
  std::string output_failure;
  auto lost = [&](const std::string& why) {
    if (output_failure.empty()) output_failure = why;
  };
  auto outputs_lost = [&] { return r.output_failed || !output_failure.empty(); };
  RunSummary s;
  auto set_status = [&] {
    const bool interrupted = r.interrupted && !outputs_lost();
    s.status = r.ok && !outputs_lost() ? "ok" : interrupted ? "interrupted" : "failed";
    if (s.status == "failed")
      s.failure = output_failure.empty() ? r.failure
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
#if LOOPSIM_WITH_RENDER
  if (frames) {
    try {
      frames->finish();
      frames_note = std::to_string(frames->frames()) + " frames in " + frames->folder().string() + "/";
      if (o.video && r.ok) frames_note += "; " + write_video(dir, scene->render.fps);
    } catch (const std::exception& e) {
      lost(e.what());
    }
  }
#endif
  const RunStats& st = r.stats;

  const int stop_signo = o.stop ? *o.stop : 0;
  const char* signal_name = stop_signal_name(stop_signo);
  out.stop_signal = stop_signo;
  set_status();
  const bool failed_before_the_plot = s.status == "failed";
  if (r.interrupted) s.interrupted_by = signal_name;
  s.scene = o.scene;
  s.model = scene->model;
  s.method = to_string(scene->solver.method);
  s.integrator = to_string(scene->solver.integrator);
  s.linear_solver = to_string(scene->solver.linear);
  s.tolerance = scene->solver.tolerance;
  s.step = scene->solver.step;
  s.projection_tolerance = scene->solver.projection_tolerance;
  s.overrides = o.sets;
  for (const AppliedOverride& a : applied_overrides) {
    ModelOverrideRecord x;
    x.key = "model_overrides." + a.key;
    x.value = a.text;
    x.given_at = a.where.prefix();
    for (size_t i = 0; i < a.names.size(); ++i) x.elements.push_back({a.names[i], a.previous[i]});
    s.model_overrides.push_back(std::move(x));
  }
  s.t_end = r.t_end;
  s.duration = T;
  s.stats = st;
  s.mechanical_energy_initial = energy_start;
  s.mechanical_energy_final = sim->energy(state);
  s.ngc = model->ngc();
  s.ncn = model->ncn();
  s.dof = model->ngc() - rank;
  std::string vehicle_note;
  if (channels) {
    s.initial_state = initial;
    if (scene->steering) {
      s.iso7401 = step_steer_metrics(*channels);
      std::ostringstream n;
      n.precision(4);
      n << "  ISO 7401 (from 50 % of the steering input):";
      for (const auto& [name, m] : *s.iso7401)
        n << "\n    " << name << ": steady " << m.steady_state << ", response time " << m.response_time << " s, peak "
          << m.peak_value << " at " << m.peak_time << " s, overshoot " << 100.0 * m.overshoot << " %"
          << (m.settled ? "" : " (not settled: " + m.note + ")");
      vehicle_note = n.str() + "\n";
    }
    try {
      const fs::path plot = dir / "plots" / (scene->name + ".png");
      plot_vehicle(*channels, scene->name + ": " + (r.ok ? "" : "FAILED, ") + to_string(scene->solver.method) + ", " + to_string(scene->solver.integrator), plot);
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
    ReferenceErrorRecord re;
    try {
      const ReferenceError e = compare_with_reference(*scene->reference, dir.string());
      re.error = e;
      if (!scene->reference->file.empty()) re.file = fs::absolute(scene->reference->file).lexically_normal().string();
      reference_note = "  reference: max abs error " + sci(e.max_abs) + " (" + e.worst_column + " at t = " + sci(e.worst_t) + " s; " +
                       std::to_string(e.rows) + " rows x " + std::to_string(e.columns) + " columns of " + e.output + ".csv) against " +
                       e.source + ".\n";
    } catch (const InputError& e) {
      // Reported at the scene's reference block, which is what has to change.
      reference_failure = InputError(scene->reference->where, e.message() + " (" + e.where().prefix() + ")").what();
      re = ReferenceErrorRecord{};
      re.failure = reference_failure;
    }
    s.reference_error = re;
  }
  // summary.json through a temp file and a rename: it is whole, or the previous one, never a part.
  set_status();
  s.failure_key_last = s.status == "failed" && !failed_before_the_plot;
  try {
    write_file_atomic((dir / "summary.json").string(), run_summary_text(s));
  } catch (const OutputError& e) {
    lost(e.what());
    set_status();  // the caller's copy says what the folder lacks
  }
  out.summary = s;
  if (!reference_failure.empty() && r.ok && !outputs_lost())
    return bad_input(reference_failure);  // bad input: one line, nothing on stdout

  std::ostringstream rep;
  rep << "loopsim run " << o.scene << ": " << (r.ok && !outputs_lost() ? "finished" : r.interrupted && !outputs_lost() ? "INTERRUPTED" : "FAILED") << " at t = " << r.t_end << " s of " << T
      << " s (" << to_string(scene->solver.method) << ", " << to_string(scene->solver.integrator) << ", tolerance " << sci(scene->solver.tolerance) << ").\n"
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
  out.report = rep.str();

  const std::string at = SourceLocation{o.scene, 0}.prefix();
  if (outputs_lost())
    return failed(at + ": error: outputs lost: " + SourceLocation::one_line(r.output_failed ? r.failure : output_failure));
  if (r.interrupted) {
    std::ostringstream m;
    m << at << ": error: interrupted by " << signal_name << " at t = " << r.t_end << " s of " << T
      << " s; the rows up to there and summary.json (status \"interrupted\") are in " << dir.string() << "/";
    out.exit = RunExit::Interrupted;
    out.error = m.str();
    return out;
  }
  if (!r.ok)
    return failed(at + ": error: " + (render_failed ? "" : "the simulation failed at ") + SourceLocation::one_line(r.failure));
  out.exit = RunExit::Ok;
  return out;
}

}  // namespace loopsim
