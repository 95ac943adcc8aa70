// run_scene: one scene simulated to its outputs in a folder — the CSVs the scene asks for, the
// scene copy, rendered frames (and a video), the vehicle plot, the ISO 7401 figures, the
// comparison with the scene's reference block, and summary.json (status "running" first, the
// final one replacing it at the end) — returned as a RunOutcome with the summary, how the run
// ended and the report text. This is `loopsim run` without its command line: it prints nothing
// and installs no signal handler (the caller owns the process; it passes a stop flag).
#pragma once

#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/run_summary.hpp"
#include "model/scene.hpp"
#include "parse/urdf.hpp"
#include "sim/load.hpp"  // scene_model_options

namespace loopsim {

struct RunRequest {
  std::string scene;                      // the scene file (YAML)
  std::vector<std::string> sets;          // overrides, "key=value" (loopsim run --set)
  std::string out;                        // the output folder; empty: out/<scene name>
  std::vector<std::string> package_path;  // folders searched for package:// meshes
  bool video = false;                     // with render.enabled and ffmpeg on the PATH: DIR/video.mp4
  // Called during the step loop with the simulated time, the scene's duration and the wall time.
  std::function<void(double t, double duration, double wall_s)> progress;
  // Non-zero (the signal number, set by the caller's handler): the run stops at its next step, as
  // an interrupted run with the rows so far and summary.json status "interrupted".
  const volatile std::sig_atomic_t* stop = nullptr;
  // Each warning (FILE:LINE: warning: ...) as it arises; they are also in RunOutcome::warnings.
  std::function<void(const std::string&)> on_warning;
  // Called once the output folder is locked and summary.json says "running", before the outputs
  // are opened: from there on a stop request ends the run cleanly (the CLI installs its SIGINT
  // and SIGTERM handlers here; before it a signal ends the process).
  std::function<void()> on_folder_claimed;
};

// How a run ended; the CLI's exit codes are 0, 1, 2 and 128 + the signal.
enum class RunExit {
  Ok,           // finished, every output written
  Failed,       // the simulation failed or outputs were lost
  BadInput,     // the scene, model, folder or reference block is wrong (nothing simulated, or the reference)
  Interrupted,  // stopped by the stop flag
};

struct RunOutcome {
  RunExit exit = RunExit::Failed;
  int stop_signal = 0;                // the stop flag's value at the end (Interrupted: the signal)
  std::filesystem::path dir;          // the output folder (empty when the scene did not load)
  std::optional<RunSummary> summary;  // the final summary, once the run has one (written, or attempted)
  std::vector<std::string> warnings;  // as passed to on_warning
  // The report `loopsim run` prints on stdout; empty when the run ended before simulating, and
  // when the reference block could not be compared (bad input: only the error is printed).
  std::string report;
  std::string error;                  // one line, FILE:LINE: error: ...; empty when Ok
  bool simulated = false;             // the step loop ran (progress may have been reported)
};

RunOutcome run_scene(const RunRequest& request);

// "SIGINT", "SIGTERM", or "a signal".
inline const char* stop_signal_name(int signo) { return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "a signal"; }

}  // namespace loopsim
