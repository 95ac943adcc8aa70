// loopsim's C++ API in one header.
//
//   auto loaded = loopsim::load_scene("models/examples/four_bar.yaml");   // scene + its model
//   loopsim::Simulation sim(loaded->model, loaded->scene);               // one run's Data
//   sim.start(sim.initial_state());                                       // assembled, t = 0
//   while (sim.time() < 2.0) {
//     const double angle = sim.joint_position("crank"), rate = sim.joint_velocity("crank");
//     sim.set_joint_effort("crank", 5.0 * (1.0 - angle) - 0.5 * rate);   // a PD loop
//     sim.step();
//   }
//   loopsim::RunResult r = sim.finish();
//
// What is here, by layer (each header's comment says more):
//   Model        model/model.hpp        immutable, from a URDF with loop tags (parse/urdf.hpp)
//   Scene        model/scene.hpp        effects, drivers, initial state, solver, outputs (parse/scene_yaml.hpp)
//   Simulation   sim/simulation.hpp     the Data of one run: start / step / advance_to / finish,
//                                       state, accelerations, multipliers, inputs between steps
//   stages       dynamics/, solver/     free functions: kinematics, constraints, forces, KKT, projections
//   outputs      io/csv_outputs.hpp     CSV sinks; sim/reactions.hpp joint reactions;
//                vehicle/vehicle_channels.hpp vehicle channels; io/model_report.hpp the `check` report
//   errors       common/error.hpp       InputError (FILE:LINE: error: ...), OutputError
#pragma once

#include "common/error.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/kinematics.hpp"
#include "io/csv_outputs.hpp"
#include "io/model_report.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"
#include "model/state.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/load.hpp"
#include "sim/reactions.hpp"
#include "sim/simulation.hpp"
#include "solver/mobility.hpp"
#include "vehicle/vehicle_channels.hpp"

namespace loopsim {

// loopsim's version (the project's, from CMake).
const char* version();

}  // namespace loopsim
