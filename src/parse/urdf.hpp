// Reading URDF files extended with loop-closing joints into a RobotSpec (and from there a Model).
//
// urdfdom reads the standard part (links, inertials, visuals, materials, tree joints); tinyxml2
// reads the document first, for line numbers, for the checks urdfdom does not make (a link with
// two parents, which urdfdom silently overwrites; unknown names) and for the extension elements:
//
//   <loop name type>          canonical: <predecessor link><origin/></predecessor>,
//                             <successor link><origin/></successor>, <axis/>, <axis2/>, <length/>
//   <loop_joint name type>    legacy Drake / Isaac Sim / Dojo: <link1 link xyz rpy/> and <link2 .../>,
//                             or with a nested <origin/>; link1 is the predecessor
//   <constraint type="position">   URDF+ draft: point coincidence of predecessor and successor origins
//   <loop_constraint>         URDF+ draft: <parent link/> <child link/> <parent_origin/> <child_origin/>
//   <drake:ball_constraint>   Drake: body_A/body_B names and p_AP/p_BQ points
//   <coupling name>           URDF+: <predecessor link/> <successor link/> <ratio value/>
//
// No header of loopsim's includes urdfdom or tinyxml2 but urdf.cpp.
#pragma once

#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/model.hpp"
#include "model/spec.hpp"

namespace loopsim {

struct UrdfOptions {
  std::vector<std::string> package_path;  // searched before the environment's package path
  bool strict = false;                    // warnings are errors
  bool resolve_meshes = true;             // a mesh file that does not exist is an error
};

// Throws InputError ("FILE:LINE: error: ...") for bad input; warnings go to `diagnostics`.
RobotSpec parse_urdf_file(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics);
// `file` names the document in messages; relative mesh paths are resolved against `base_dir`.
RobotSpec parse_urdf_string(const std::string& xml, const std::string& file, const std::string& base_dir,
                            const UrdfOptions& options, Diagnostics& diagnostics);

// parse_urdf_file + build_model; with options.strict the first warning is thrown as an error.
Model load_model(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics);

}  // namespace loopsim
