// Reading scene files (YAML, README "Scene file") into a Scene.
//
// Every problem throws InputError at the offending key's line: YAML syntax, unknown keys, wrong
// types, impossible values, unknown method/integrator/effect names, and --set overrides that name
// no scalar key. Names of joints and links are checked later, against the Model.
#pragma once

#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/scene.hpp"

namespace loopsim {

// Effects a scene may list: the names of the registered force elements, in their table's order
// (dynamics/force_element.hpp).
const std::vector<std::string>& known_effects();

// overrides: "dotted.key=value" (e.g. "solver.tolerance=1e-6"), applied before validation.
Scene parse_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});
Scene parse_scene_string(const std::string& yaml, const std::string& file, const std::string& base_dir,
                         const std::vector<std::string>& overrides = {});

// The scene file as YAML again, with its model (and reference file) paths made absolute, for the output folder (so that
// `loopsim render DIR` finds the model from the copy). Overrides are not applied: summary.json
// records them.
void write_scene_copy(const std::string& scene_path, const Scene& scene, const std::string& destination);

}  // namespace loopsim
