// The loopsim command line: one executable, one file per subcommand.
#pragma once

#include <CLI/CLI.hpp>

#include "app/run_scene.hpp"  // scene_model_options, stop_signal_name

namespace loopsim::cli {

// Exit codes shared by every subcommand.
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;    // the computation failed (no convergence, NaN)
constexpr int kExitBadInput = 2;  // the input is wrong: FILE:LINE: error: ...

// Registers `check` on app; the returned callback runs it when selected.
std::function<int()> add_check(CLI::App& app);
std::function<int()> add_run(CLI::App& app);
std::function<int()> add_render(CLI::App& app);
std::function<int()> add_sweep(CLI::App& app);
std::function<int()> add_kc(CLI::App& app);

}  // namespace loopsim::cli
