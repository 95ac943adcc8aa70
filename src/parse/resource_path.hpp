// Resolution of resource URIs in model files (meshes, textures):
//   package://NAME/rest   searched in every folder of the package path: DIR/NAME/rest, or DIR/rest
//                         when DIR itself is called NAME; then in the model file's ancestors the
//                         same way (a URDF inside its own package finds its meshes);
//                         (a `..` that climbs above the package root is an error, not a lookup);
//   file:///abs/path      and absolute paths: as they are (loopsim check lists them);
//   relative/path         relative to the model file's folder.
// The package path is the --package-path list, then $LOOPSIM_PACKAGE_PATH and $ROS_PACKAGE_PATH
// (colon-separated).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace loopsim {

std::vector<std::string> default_package_path();  // from the environment

// The path of an existing regular file, or nullopt; `searched` receives the candidates tried.
// Throws std::invalid_argument for a package:// URI whose path leaves the package root.
std::optional<std::string> resolve_resource(const std::string& uri, const std::string& model_dir,
                                            const std::vector<std::string>& package_path,
                                            std::vector<std::string>* searched = nullptr);

}  // namespace loopsim
