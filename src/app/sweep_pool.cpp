// sweep_pool: the plan's runs as child processes, at most max_jobs at once (see sweep_pool.hpp).
#include "app/sweep_pool.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace loopsim::sweep {

namespace fs = std::filesystem;

std::string child_status_text(const ChildResult& f) {
  return f.exit_code == 0 ? "ok" : f.exit_code == 1 ? "failed" : f.exit_code == 2 ? "bad input" : f.note;
}

std::vector<ChildResult> run_children(const Plan& p, const std::vector<const RunSpec*>& jobs, int max_jobs,
                                      const volatile std::sig_atomic_t* stop, const ChildFinished& on_finished) {
  auto stop_asked = [stop] { return stop && *stop != 0; };
  std::vector<ChildResult> done(jobs.size());
  std::map<pid_t, std::pair<size_t, std::chrono::steady_clock::time_point>> running;
  size_t next = 0, finished = 0;
  auto start = [&](size_t i) {
    const RunSpec& r = *jobs[i];
    std::error_code ec;
    fs::remove_all(r.dir, ec);
    fs::create_directories(r.dir);
    const std::vector<std::string> argv = run_argv(p, r);
    std::vector<char*> cargv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    const std::string log = (r.dir / "log.txt").string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      done[i].note = std::string("could not start: ") + std::strerror(rc);
      ++finished;
      return;
    }
    running[pid] = {i, std::chrono::steady_clock::now()};
  };
  // A stop: no new run starts; the running ones get SIGTERM once (a terminal's Ctrl-C reached them
  // already as SIGINT; a second SIGINT would end them by the default action, a SIGTERM only
  // confirms the stop) and end as runs do, with status "interrupted".
  bool forwarded = false;
  while (finished < jobs.size()) {
    if (stop_asked()) {
      if (!forwarded)
        for (const auto& [pid, info] : running) ::kill(pid, SIGTERM);
      forwarded = true;
      if (running.empty()) break;
    }
    while (!stop_asked() && next < jobs.size() && static_cast<int>(running.size()) < max_jobs) start(next++);
    if (running.empty()) continue;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);  // polled, so that a stop is seen within 20 ms
    if (pid == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const auto [i, t0] = it->second;
    running.erase(it);
    ChildResult& f = done[i];
    f.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (WIFEXITED(status))
      f.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status))
      f.note = "killed by signal " + std::to_string(WTERMSIG(status));
    ++finished;
    if (on_finished) on_finished(finished, jobs.size(), *jobs[i], f);
  }
  return done;
}

}  // namespace loopsim::sweep
