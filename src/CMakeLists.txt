# loopsim::core — the library. Folders in layers, each including only those before it:
#   common → model → dynamics → solver → io → parse → sim → vehicle → loopsim (the umbrella header)
# (io: output sinks and files; parse: URDF and scene readers; sim: Simulation, reactions,
# load_scene; vehicle: what only vehicles use — tyres and their laws, steering and speed control,
# the vehicle channels, ISO 7401, the K&C rig). tools/check-layers (ctest folder_layers) holds it.
# Force elements of every folder register in dynamics/'s table (force_element_table.cpp names
# them by declaration only); Effects holds the vehicle elements' parts boxed (common/boxed.hpp),
# declared but not included.
# Only parse/urdf.cpp sees urdfdom and tinyxml2.
# Above it, in render/: loopsim::image (images, PNG, plots; no GL) and, with LOOPSIM_WITH_RENDER,
# loopsim::render (the frames); then loopsim::app (app/, a scene run to its outputs and
# summary.json), then the command line (tools/loopsim).
add_library(loopsim_core
  model/joint_type.cpp
  model/model.cpp
  model/model_element.cpp
  model/model_builder.cpp
  model/model_overrides.cpp
  model/solver_settings.cpp
  parse/resource_path.cpp
  parse/urdf.cpp
  parse/loops_sidecar.cpp
  parse/scene_yaml.cpp
  parse/yaml_document.cpp
  dynamics/kinematics.cpp
  dynamics/constraints.cpp
  solver/assembly.cpp
  solver/mobility.cpp
  solver/gram_rank.cpp
  solver/integrators.cpp
  solver/kkt.cpp
  solver/block_ldlt.cpp
  solver/projection.cpp
  solver/dynamics.cpp
  dynamics/chassis.cpp
  dynamics/driver_profile.cpp
  dynamics/effects.cpp
  dynamics/joint_springs.cpp
  dynamics/spring_dampers.cpp
  dynamics/bump_stops.cpp
  dynamics/antiroll_bars.cpp
  dynamics/force_element_table.cpp
  solver/equilibrium.cpp
  sim/simulation.cpp
  sim/reactions.cpp
  sim/load.cpp
  loopsim/version.cpp
  vehicle/tire_models.cpp
  vehicle/tires.cpp
  vehicle/vehicle_control.cpp
  vehicle/iso7401.cpp
  vehicle/vehicle_channels.cpp
  vehicle/kc_rig.cpp
  io/csv_outputs.cpp
  io/reference_error.cpp
  io/files.cpp
  io/model_report.cpp
)
add_library(loopsim::core ALIAS loopsim_core)
set_target_properties(loopsim_core PROPERTIES EXPORT_NAME core)
if(LOOPSIM_FUZZ)
  set_source_files_properties(
    model/joint_type.cpp model/model.cpp model/model_builder.cpp parse/resource_path.cpp parse/urdf.cpp
    parse/loops_sidecar.cpp parse/scene_yaml.cpp parse/yaml_document.cpp solver/assembly.cpp solver/mobility.cpp solver/gram_rank.cpp
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
target_include_directories(loopsim_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/loopsim>)
target_link_libraries(loopsim_core
  PUBLIC Eigen3::Eigen
  PRIVATE ${urdfdom_LIBRARIES} tinyxml2::tinyxml2 yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(loopsim_core PRIVATE ${urdfdom_INCLUDE_DIRS})
target_compile_definitions(loopsim_core PRIVATE LOOPSIM_VERSION="${PROJECT_VERSION}")

# The run-a-scene layer, above core, image and render (app/CMakeLists.txt).
add_subdirectory(app)
