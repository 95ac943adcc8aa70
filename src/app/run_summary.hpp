// RunSummary: what a run's summary.json holds, and its one JSON mapping (nlohmann ordered_json).
// Everything that writes summary.json (run_scene) and everything that reads it (loopsim sweep,
// loopsim render) goes through this type, so the file has one definition of its keys.
//
// to_json writes the keys in their documented order; a figure that is not finite is written as
// null. The reader tolerates missing keys (an older or unfinished run), as the sweep always has: a
// missing, null or non-numeric figure reads as NaN, a count as -1, a string as empty, a block as
// absent. A string, flag, list or block of the wrong type is a malformed file: RunSummaryError.
#pragma once

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/reference_error.hpp"
#include "sim/simulation.hpp"
#include "vehicle/iso7401.hpp"

namespace loopsim {

// One model_overrides entry this run applied: its key, the value given and where, and each
// element it matched with the element's value in the file (one number, or three).
struct ModelOverrideRecord {
  struct Element {
    std::string name;
    std::vector<double> file_value;  // one value is written as a number, more as an array
  };
  std::string key;       // "model_overrides.spring.*.stiffness"
  std::string value;     // as given
  std::string given_at;  // FILE:LINE, or --set:0
  std::vector<Element> elements;
};

// A vehicle's settled initial state (scenes with outputs.channels).
struct InitialStateRecord {
  static constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
  double chassis_com_height_m = NaN, chassis_frame_height_m = NaN;  // above the road
  double fz_fl_n = NaN, fz_fr_n = NaN, fz_rl_n = NaN, fz_rr_n = NaN;  // wheel loads
  bool equilibrium = false;                                          // a static solve was made:
  long equilibrium_iterations = -1;                                  //   its Newton steps
  double equilibrium_force_residual_n = NaN;                         //   and final residual
};

// The comparison with the scene's reference block: the error, or why it could not be measured.
struct ReferenceErrorRecord {
  std::string failure;    // non-empty: the comparison's one-line error, and nothing else
  ReferenceError error;   // max_abs, worst_column, worst_t, source, output, rows, columns, per_column
  std::string file;       // the reference CSV (absolute), when the block names one
};

struct RunSummary {
  static constexpr double NaN = std::numeric_limits<double>::quiet_NaN();

  // "running" (written as the run starts: only status, scene and pid), "ok", "interrupted" or
  // "failed"; empty when the file has no status.
  std::string status;
  std::string failure;          // status "failed": one line
  // Where "failure" goes in the file: right after status, or — when only the vehicle plot,
  // written after the other keys, failed — last, as the file has always had it.
  bool failure_key_last = false;
  std::string interrupted_by;   // "SIGINT", "SIGTERM": the run was stopped by a signal
  long pid = -1;                // status "running": the process
  std::string scene, model, method, integrator, linear_solver;
  double tolerance = NaN, step = NaN, projection_tolerance = NaN;
  std::optional<std::vector<std::string>> overrides;  // the --set values (absent in a "running" file)
  std::vector<ModelOverrideRecord> model_overrides;
  double t_end = NaN, duration = NaN;
  // The figures of the run (steps, iterations, violations, energy drift); a count missing from the
  // file reads as -1 and a figure as NaN. position_projections is not in the file.
  RunStats stats;
  double mechanical_energy_initial = NaN, mechanical_energy_final = NaN;
  long ngc = -1, ncn = -1, dof = -1;
  std::optional<InitialStateRecord> initial_state;
  // ISO 7401 step-steer figures by channel, in the file's order.
  std::optional<std::vector<std::pair<std::string, StepResponseMetrics>>> iso7401;
  std::optional<ReferenceErrorRecord> reference_error;
};

// A summary.json that cannot be read as one: what() is "FILE: error: not a readable run summary:
// DETAIL"; detail() is the parser's or the mapping's own message.
class RunSummaryError : public std::runtime_error {
 public:
  RunSummaryError(const std::string& file, const std::string& detail);
  const std::string& detail() const { return detail_; }

 private:
  std::string detail_;
};

nlohmann::ordered_json to_json(const RunSummary& s);
// Throws RunSummaryError (with an empty file name) for a key of the wrong type.
RunSummary run_summary_from_json(const nlohmann::ordered_json& j);

// DIR/summary.json: std::nullopt when there is none; RunSummaryError when it is not valid JSON or
// not a summary.
std::optional<RunSummary> read_run_summary(const std::filesystem::path& dir);

// The text written to summary.json: to_json, two-space indents, a final newline.
std::string run_summary_text(const RunSummary& s);

}  // namespace loopsim
