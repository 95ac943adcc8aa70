#include "sim/load.hpp"

#include "parse/scene_yaml.hpp"

namespace loopsim {

UrdfOptions scene_model_options(const Scene& scene, const std::vector<std::string>& package_path) {
  UrdfOptions o;
  o.package_path = package_path;
  o.loops_file = scene.loops;
  o.base = scene.floating_base ? BaseMode::Floating : BaseMode::Fixed;
  o.overrides = scene.model_overrides;
  return o;
}

std::unique_ptr<LoadedScene> load_scene(const std::string& scene_file, const std::vector<std::string>& overrides,
                                        const std::vector<std::string>& package_path) {
  auto loaded = std::make_unique<LoadedScene>();
  loaded->scene = parse_scene_file(scene_file, overrides);
  UrdfOptions options = scene_model_options(loaded->scene, package_path);
  options.applied = &loaded->applied;
  Diagnostics diagnostics;
  loaded->model = load_model(loaded->scene.model, options, diagnostics);
  loaded->warnings = diagnostics.warnings;
  return loaded;
}

}  // namespace loopsim

