// sweep_batch: a plan written out for running elsewhere — DIR/plan.json, DIR/jobs.txt (one shell
// command per run, the reference run first, for `parallel --jobs N < jobs.txt`) and
// DIR/sweep.sbatch (a Slurm job array whose task i runs line i of jobs.txt, with the collect step
// to run after it in its comments). `loopsim sweep --collect DIR` reads the results back.
#pragma once

#include "app/sweep_plan.hpp"

namespace loopsim::sweep {

// Writes plan.json, jobs.txt and sweep.sbatch into p.base (creating p.base/runs). `jobs` is the
// number of runs at once planned for one machine (said in the sbatch comments). Throws BadInput,
// before writing any file, when an argument cannot be written on one line.
void write_plan_files(const Plan& p, int jobs);

}  // namespace loopsim::sweep
