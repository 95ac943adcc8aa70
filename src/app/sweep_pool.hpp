// sweep_pool: the runs of a plan made on this machine, each a `loopsim run` child process (the
// plan's executable, stdin from /dev/null, stdout and stderr to runs/<id>/log.txt, in a fresh
// folder), at most max_jobs at once. The pool installs no signal handler and prints nothing: the
// caller passes a stop flag (non-zero once a stop was asked for, e.g. set by its SIGINT/SIGTERM
// handler) and hears of each finished child through a callback.
#pragma once

#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "app/sweep_plan.hpp"

namespace loopsim::sweep {

// How one child ended.
struct ChildResult {
  int exit_code = -1;  // loopsim run's exit code; -1: killed by a signal or not started
  std::string note;    // why there is no exit code ("killed by signal 9", "could not start: ...")
  double wall = 0;     // seconds from its start to its end
};

// "ok", "failed", "bad input", or the note (loopsim run's exit codes 0, 1, 2).
std::string child_status_text(const ChildResult& r);

// Called as each child ends: how many have ended (including this one), of how many, which run.
using ChildFinished = std::function<void(size_t finished, size_t total, const RunSpec& run, const ChildResult& result)>;

// Runs `jobs` in order, at most max_jobs at once; returns how each ended, in the order of `jobs`.
// Once *stop is non-zero no new child starts and the running ones get SIGTERM once (a terminal's
// Ctrl-C reached them already as SIGINT); they end as interrupted runs. The children not started
// keep exit_code -1 and an empty note.
std::vector<ChildResult> run_children(const Plan& p, const std::vector<const RunSpec*>& jobs, int max_jobs,
                                      const volatile std::sig_atomic_t* stop, const ChildFinished& on_finished = {});

}  // namespace loopsim::sweep
