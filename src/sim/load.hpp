// A scene file and the model it names, read the way `loopsim run` reads them: the scene with its
// --set overrides, then its model with the scene's loop sidecar, base and model_overrides.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/scene.hpp"
#include "parse/urdf.hpp"

namespace loopsim {

// How a scene's model is read: its loop sidecar, base and model_overrides; package:// meshes are
// searched in package_path (and $LOOPSIM_PACKAGE_PATH).
UrdfOptions scene_model_options(const Scene& scene, const std::vector<std::string>& package_path = {});

// The two together. A Simulation keeps references to both: keep this object alive (and in place)
// while it runs — hence it is handed out behind a pointer.
struct LoadedScene {
  Scene scene;
  Model model;
  std::vector<Diagnostic> warnings;       // the model's, in file order
  std::vector<AppliedOverride> applied;   // what the scene's model_overrides changed
};

// Throws InputError (FILE:LINE: error: ...) for a bad scene or model.
std::unique_ptr<LoadedScene> load_scene(const std::string& scene_file, const std::vector<std::string>& overrides = {},
                                        const std::vector<std::string>& package_path = {});

}  // namespace loopsim
