// The loopsim command line: one executable, one file per subcommand.
#pragma once

#include <CLI/CLI.hpp>

#include "model/scene.hpp"
#include "parse/urdf.hpp"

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

// How a scene's model is read: its loop sidecar, base and model_overrides; missing meshes are warnings (rendering
// draws stand-ins for them).
inline UrdfOptions scene_model_options(const Scene& scene, const std::vector<std::string>& package_path) {
  UrdfOptions o;
  o.package_path = package_path;
  o.loops_file = scene.loops;
  o.base = scene.floating_base ? BaseMode::Floating : BaseMode::Fixed;
  o.overrides = scene.model_overrides;
  return o;
}

}  // namespace loopsim::cli
