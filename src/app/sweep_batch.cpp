// sweep_batch: plan.json, jobs.txt and the Slurm job array (see sweep_batch.hpp).
#include "app/sweep_batch.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace loopsim::sweep {

namespace fs = std::filesystem;

void write_plan_files(const Plan& p, int jobs) {
  // Every line first: an argument that cannot be written (a line break) stops before any file is.
  std::vector<std::string> lines;
  if (p.reference_run) lines.push_back(job_line(p, *p.reference_run));
  for (const auto& r : p.runs) lines.push_back(job_line(p, r));
  shell_quote((p.base / "slurm-%A_%a.out").string());  // checked: the #SBATCH line holds it
  fs::create_directories(p.base / "runs");
  std::ofstream(p.base / "plan.json") << plan_json(p).dump(2) << "\n";
  {
    std::ofstream f(p.base / "jobs.txt");
    for (const auto& l : lines) f << l << "\n";
  }
  const std::string jobs_txt = shell_quote((p.base / "jobs.txt").string());
  std::ofstream s(p.base / "sweep.sbatch");
  s << "#!/bin/bash\n"
    << "# Slurm job array of the loopsim sweep of " << shell_quote(p.scene) << ": array task i runs line i of jobs.txt.\n";
  if (p.reference_run)
    s << "# Line 1 is the reference run. The other runs do not need it: only `loopsim sweep --collect` does, so it\n"
      << "# must have finished before the collect step, not before the other tasks. After the array, e.g.:\n";
  else
    s << "# After the array, e.g.:\n";
  s << "#   sbatch --dependency=afterany:<array job id> --wrap " << shell_quote(shell_quote(p.exe.string()) + " sweep --collect " + shell_quote(p.base.string())) << "\n"
    << "# (" << jobs << " jobs at once were planned for one machine; append %K to --array to throttle to K tasks.)\n"
    << "#SBATCH --job-name=loopsim-sweep\n"
    << "#SBATCH --array=1-" << lines.size() << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --output=" << (p.base / "slurm-%A_%a.out").string() << "\n"
    << "set -euo pipefail\n"
    << "line=$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" " << jobs_txt << ")\n"
    << "exec bash -c \"$line\"\n";
}

}  // namespace loopsim::sweep
