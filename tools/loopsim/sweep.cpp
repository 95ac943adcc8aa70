// loopsim sweep SCENE.yaml [--grid KEY=V1,V2,...]... [--sample N --range KEY=LO:HI...] [--jobs N] [--out DIR] [--plan-only] [--resume] [--set KEY=V]...
// loopsim sweep --collect DIR... [--out DIR]
//
// Work-precision sweeps: the Cartesian product of the --grid values, each grid point one
// `loopsim run` process (this executable, /proc/self/exe), at most --jobs at once; the error of
// every run against the scene's `reference` block, or else against a reference run made here at
// much tighter settings; DIR/sweep.csv, DIR/work_precision.png (CPU time against error, log-log)
// and the Pareto front (the cheapest run reaching each decade of accuracy).
//
// Beyond one machine: --plan-only writes DIR/jobs.txt (one shell command per line, for GNU
// parallel), DIR/sweep.sbatch (a Slurm job array over those lines) and DIR/plan.json, and
// `--collect DIR` builds the same table, diagram and front from the finished run folders (the
// missing and failed runs' commands in DIR/missing.txt; --resume runs them here).
//
// Parameter studies: --sample N draws N design points over the --range KEY=LO:HI keys (usually
// model_overrides.*), each run with the grid's product; sweep.csv gains the ISO 7401 figures, and
// the sensitivity summary (a linear fit per metric) goes to sensitivity.csv and sensitivity.png.
//
// The sweep itself is library code (src/app/sweep_*: the plan, the process pool, the collection
// and report, the batch files); this file is its command line: the options, the SIGINT/SIGTERM
// handlers, what is printed, and the exit code.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <thread>

#include "app/sweep_batch.hpp"
#include "app/sweep_collect.hpp"
#include "app/sweep_plan.hpp"
#include "app/sweep_pool.hpp"
#include "app/sweep_report.hpp"
#include "app/sweep_text.hpp"
#include "commands.hpp"
#include "common/error.hpp"
#include "stop_signals.hpp"

namespace loopsim::cli {

namespace {

namespace fs = std::filesystem;
using sweep::BadInput;

struct Options {
  sweep::PlanRequest plan;  // scene, --set, --grid, --reference-set, --sample, --range, --design, --seed, --error-columns, --out
  int jobs = 0;
  bool plan_only = false;
  std::vector<std::string> collect;
  bool resume = false;
};

// The collected report printed (stdout, then the failure on stderr); exit 1 when it failed.
int print_report(const sweep::Plan& p, const fs::path& out_dir) {
  const sweep::SweepReport r = sweep::report_sweep(p, out_dir, std::cout);
  if (!r.error.empty()) std::cerr << r.error << "\n";
  return r.failed ? kExitFailed : kExitOk;
}

int run_sweep(const Options& o) {
  const sweep::PlanRequest& req = o.plan;
  if (!o.collect.empty()) {
    if (!req.scene.empty() || !req.grid.empty() || o.plan_only || req.sample || !req.ranges.empty() || o.resume)
      throw BadInput("--collect builds the table from finished runs: give no SCENE, --grid, --sample, --range, --resume or --plan-only with it");
    const sweep::CollectTarget t = sweep::plan_for_collect(o.collect, req.error_columns, req.out);
    return print_report(t.plan, t.out_dir);
  }
  if (req.scene.empty()) throw BadInput("give a SCENE.yaml to sweep, or --collect DIR... to collect finished runs");
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  if (o.resume && o.plan_only)
    throw BadInput("--resume runs the missing and failed runs here; for other machines, `--collect DIR` writes their commands to DIR/missing.txt");
  sweep::PlanRequest with_exe = req;  // the runs are made by this executable
  std::error_code ec;
  with_exe.executable = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find this executable through /proc/self/exe: " + ec.message());
  const sweep::Plan p = sweep::make_plan(with_exe);
  // --resume: the same plan as the folder's, and only the runs without an ok summary.json.
  const std::set<std::string> done = o.resume ? sweep::runs_done_for_resume(p) : std::set<std::string>{};
  sweep::write_plan_files(p, jobs);
  const size_t n = p.runs.size() + (p.reference_run ? 1 : 0);
  if (o.plan_only) {
    std::cout << "loopsim sweep " << p.scene << ": planned " << p.runs.size() << " runs" << (p.reference_run ? " and the reference run" : "")
              << " (" << n << " commands).\n"
              << "  errors against " << p.reference_description << ".\n";
    if (!p.step_note.empty()) std::cout << "  " << p.step_note << ".\n";
    std::cout << "  " << (p.base / "jobs.txt").string() << ": one command per line" << (p.reference_run ? " (the reference first)" : "") << "\n"
              << "  " << (p.base / "sweep.sbatch").string() << ": Slurm job array 1-" << n << "\n"
              << "  " << (p.base / "plan.json").string() << ": grid, ids and settings\n"
              << "  run them, e.g. `parallel --jobs " << jobs << " < " << (p.base / "jobs.txt").string() << "` or `sbatch "
              << (p.base / "sweep.sbatch").string() << "`, then `loopsim sweep --collect " << p.base.string() << "`.\n";
    return kExitOk;
  }
  std::vector<const sweep::RunSpec*> queue;
  if (p.reference_run && !done.count(p.reference_run->id)) queue.push_back(&*p.reference_run);  // first: usually the longest
  for (const auto& r : p.runs)
    if (!done.count(r.id)) queue.push_back(&r);
  if (o.resume) std::cerr << "sweep: resuming: " << done.size() << " runs done, " << queue.size() << " to run\n";
  std::cerr << "sweep: " << queue.size() << " runs, " << jobs << " at a time, in " << (p.base / "runs").string() << "/\n";
  if (p.reference_run) std::cerr << "sweep: no reference block in the scene: " << p.reference_description << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  // SIGINT/SIGTERM (stop_signals.hpp): no new run starts, the running ones are stopped.
  install_stop_handlers();
  sweep::run_children(p, queue, jobs, &stop_signal_flag(), [](size_t finished, size_t total, const sweep::RunSpec& r, const sweep::ChildResult& f) {
    std::fprintf(stderr, "sweep: [%zu/%zu] %s: %s (%.2f s)\n", finished, total, r.id.c_str(), sweep::child_status_text(f).c_str(), f.wall);
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int rc = print_report(p, p.base);
  if (const int signo = stop_signal()) {  // the table of what finished is written; the rest: --resume
    std::cerr << SourceLocation{p.base.string(), 0}.prefix() << ": error: interrupted by " << stop_signal_name(signo)
              << "; the finished runs are in sweep.csv, `loopsim sweep --resume` with the same arguments runs the rest\n";
    return 128 + signo;
  }
  std::cout << "  sweep wall time " << sweep::fmt(wall, 3) << " s for " << queue.size() << " processes, " << jobs << " at a time.\n";
  return rc;
}

}  // namespace

std::function<int()> add_sweep(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Work-precision sweep: runs over a grid of settings, their errors and costs, the diagram and the Pareto front");
  cmd->add_option("scene", opts->plan.scene, "Scene file (YAML)");
  cmd->add_option("--grid", opts->plan.grid,
                  "KEY=V1,V2,... or, for numbers, KEY=HI:LO (every decade from HI down to LO, e.g. solver.tolerance=1e-3:1e-10); "
                  "repeatable, the runs are the Cartesian product")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--set", opts->plan.sets, "Override a scene value in every run, e.g. --set duration=1 (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--reference-set", opts->plan.reference_sets,
                  "Override a setting of the reference run made when the scene has no reference block, after its defaults "
                  "(e.g. --reference-set solver.integrator=rk4 --reference-set solver.step=1e-5 for a scene with corners in its input tables)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--sample", opts->plan.sample, "N runs from a sampling design over the --range keys (with the --grid product at each point)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--range", opts->plan.ranges, "KEY=LO:HI: a key the --sample design varies over [LO, HI] (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--design", opts->plan.design,
                  "lhs (Latin hypercube, default), uniform (independent), normal (mean (LO+HI)/2, sd (HI-LO)/4, truncated to [LO, HI])");
  cmd->add_option("--seed", opts->plan.seed, "Seed of the design (default 1): the same seed gives the same runs on any machine");
  cmd->add_option("--error-columns", opts->plan.error_columns,
                  "COL1,COL2,...: the error per column (absolute, and relative to the column's range in the reference) in sweep.csv, "
                  "and one work-precision panel per column in its unit (without: one panel, the largest difference over every column)");
  cmd->add_flag("--resume", opts->resume, "Run only the runs of DIR/plan.json (same arguments) that have no ok summary.json: the missing and failed ones");
  cmd->add_option("--jobs", opts->jobs, "Runs at once (default: the number of cores)")->check(CLI::PositiveNumber);
  cmd->add_option("--out", opts->plan.out, "Sweep folder (default out/<scene name>_sweep): runs/<id>/, sweep.csv, work_precision.png");
  cmd->add_flag("--plan-only", opts->plan_only,
                "Only write DIR/jobs.txt (for `parallel --jobs N < jobs.txt`), DIR/sweep.sbatch (a Slurm job array) and DIR/plan.json");
  cmd->add_option("--collect", opts->collect,
                  "Build sweep.csv, the diagram and the front from finished runs: a sweep folder (with plan.json), or run folders "
                  "(the one named 'reference' is the reference run)")
      ->expected(1, 1 << 20);
  cmd->footer(
      "Accuracy: " + std::string(sweep::kStepMapping) +
      ".\nErrors: the largest absolute difference from the scene's `reference` block (see loopsim run), or, when the scene has none, "
      "from a reference run made by the sweep with dopri5 and tolerance = projection_tolerance = min(1e-12, tightest tolerance / 1000), "
      "at least 1e-13, on the scene's first CSV output (points, else joints, channels, bodies).\n"
      "CPU times are each run's own (summary.json); with --jobs above the free cores they include contention.\n"
      "Exit codes: 0 done (failed runs are reported), 1 every run failed or the reference run did, 2 bad input.");
  return [opts] {
    try {
      return run_sweep(*opts);
    } catch (const BadInput& e) {
      const std::string m = e.what();
      std::cerr << (m.find(": error: ") != std::string::npos ? m : "loopsim sweep:0: error: " + m) << "\n";
      return kExitBadInput;
    }
  };
}

}  // namespace loopsim::cli
