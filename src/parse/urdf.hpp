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
//   <constraint type="rolling">   older URDF+ spelling of <coupling> (predecessor, successor, ratio)
//   <constraint name type>    proposed urdfdom element: <parent link/> <parent_origin/> <parent_axis/>
//                             <child link/> <child_origin/> <child_axis/> (universal: the second axis)
//   <gazebo><joint name type> Gazebo/SDF: <parent>L</parent> <child>L</child> <pose>x y z r p y</pose>
//                             (the joint frame in the child link's frame), <axis><xyz/></axis>
//   a second parent joint     a <joint> whose child already has a parent: read as a loop, with a warning
//   loops sidecar (YAML)      "Extended URDF": closed_loop frame pairs, type 6d/3d, name_mot,
//                             joint_name/joint_type (read when given: UrdfOptions::loops_file)
//
// No header of loopsim's includes urdfdom or tinyxml2 but urdf.cpp.
#pragma once

#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/model.hpp"
#include "model/model_overrides.hpp"
#include "model/spec.hpp"

namespace loopsim {

enum class BaseMode { Fixed, Floating };

struct UrdfOptions {
  std::vector<std::string> package_path;  // searched before the environment's package path
  bool strict = false;                    // warnings are errors
  bool resolve_meshes = true;             // look mesh files up (a missing one is a warning, or an
                                          // error with missing_mesh_is_error)
  bool missing_mesh_is_error = false;     // set when the meshes are needed (rendering)
  std::string loops_file;                 // an "Extended URDF" sidecar (YAML/JSON) to read
  BaseMode base = BaseMode::Fixed;        // the root link welded to the ground, or free (a
                                          // floating joint from the world to the root link)
  std::vector<ModelOverride> overrides;   // a scene's model_overrides, applied to the spec last
  std::vector<AppliedOverride>* applied = nullptr;  // where to record what they changed, if anywhere
};

// The Extended URDF sidecar applied to a spec read from a URDF: its closed_loop frame pairs become
// loops (spelling "sidecar"), its joint_name/joint_type replace tree joints' types, its name_mot
// must name joints. Throws InputError at the sidecar's line.
void apply_loops_sidecar(const std::string& path, RobotSpec& spec, Diagnostics& diagnostics);

// Files beside `urdf_path` that look like loop sidecars (the URDF's stem with .yaml/.yml/.json and
// no scene 'model' key, or any YAML/JSON with a top-level 'closed_loop' key) and were not given:
// a warning each, naming the file.
void warn_unread_sidecars(const std::string& urdf_path, const std::string& given, Diagnostics& diagnostics);

// A floating base: a world link and a floating joint 'floating_base' to the root link (nothing
// when the root is already called 'world', with a warning).
void make_base_floating(RobotSpec& spec, Diagnostics& diagnostics);

// Throws InputError ("FILE:LINE: error: ...") for bad input; warnings go to `diagnostics`.
RobotSpec parse_urdf_file(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics);
// `file` names the document in messages; relative mesh paths are resolved against `base_dir`.
RobotSpec parse_urdf_string(const std::string& xml, const std::string& file, const std::string& base_dir,
                            const UrdfOptions& options, Diagnostics& diagnostics);

// parse_urdf_file, the sidecar, the base and the overrides of `options`: the spec build_model takes.
RobotSpec load_model_spec(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics);

// load_model_spec + build_model; with options.strict the first warning is thrown as an error.
Model load_model(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics);

}  // namespace loopsim
