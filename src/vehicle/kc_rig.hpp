// A kinematics-and-compliance (K&C) rig for one axle of a vehicle model, quasi-static.
//
// The rig does what a K&C machine does to a car: the chassis is clamped (six held scalars at its
// design pose), every wheel centre stands on a pad that holds its height (one held scalar per
// tyre), the steering is held by the model's own <driver> rows, and the suspension's springs,
// bump stops and anti-roll bars act (no gravity, no tyres, no dampers: a rig measures the
// suspension). At each point of an event the pads are moved and the static equilibrium solver
// (solver/equilibrium.hpp) finds the pose and the pad forces — the forces are the multipliers of
// the pad holds, nothing is differentiated by hand. Events on the chosen axle:
//  * parallel: both wheel centres through ±travel (bump steer, bump camber, half-track change,
//    wheel rate, motion ratios, roll-centre height);
//  * roll: opposite travel z_L = −(t/2)·tan φ, z_R = +(t/2)·tan φ (φ > 0 right side down, ISO
//    8855) through ±roll (roll stiffness, springs and bars separately, roll steer and camber);
//  * steer: the rack driver through ±rack (road-wheel angles, Ackermann %), on an axle whose
//    tyres a driver steers.
// Figures at the design position come from central differences of ±1 mm / ±0.05° / ±0.5 mm
// solves (second-order accurate; the rig's solves converge to 1e-9 N and 1e-12 m).
// Conventions (chassis frame C, SAE/ISO 8855): toe > 0 toe-in; camber < 0 top leaning inward;
// steer angle > 0 turning left; travel > 0 jounce (wheel up towards the body).
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "model/model.hpp"

namespace loopsim {

struct KcOptions {
  std::string axle = "front";                                    // front | rear
  std::vector<std::string> events = {"parallel", "roll", "steer"};
  std::string chassis = "chassis";                               // the clamped link
  double travel = 0.05;                                          // m, ± parallel wheel travel
  double roll_deg = 3.0;                                         // °, ± roll angle
  double rack = std::numeric_limits<double>::quiet_NaN();        // m, ± steer travel (NaN: 90 % of the joint's limit)
  int points = 21;                                               // per event, odd so that the design point is one
};

// One event's table: a column per channel, a row per point.
struct KcTable {
  std::string event;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  size_t index(const std::string& name) const;  // throws std::out_of_range for a name it has not
  std::vector<double> column(const std::string& name) const;
};

// A figure at the design position.
struct KcFigure {
  std::string key, unit, what;
  double value = std::numeric_limits<double>::quiet_NaN();
};

struct KcReport {
  std::string axle;
  double track = 0.0, wheelbase = 0.0;   // m, wheel centres at design
  std::vector<KcTable> tables;
  std::vector<KcFigure> figures;
  double figure(const std::string& key) const;  // NaN when absent
};

// The rig held at one point of its axle: the pads at design + (dz_left, dz_right) (the other
// axle's at design), the steering driver (where one steers the axle) at `rack`, the chassis
// clamped at its design pose. The pads then hold a pose with no freedom left, so the forces they
// need add over loads: `elastic` are those of the springs, bump stops and bars there, and each
// entry of `applied` those of one more load, a function adding its generalized forces at the pose
// (6·nb: force in the world frame, moment about the body origin in body axes; the world is the
// chassis's design frame), each from its own solve at the same pose.
struct KcHeld {
  VecX q;                                   // the held pose
  int left_tire = -1, right_tire = -1;      // Model::tires of the axle
  std::array<double, 2> elastic{};          // pad forces (N, upward on the wheel), left and right
  std::vector<std::array<double, 2>> applied;
};
using KcLoad = std::function<void(const VecX& q, VecX& Q)>;
KcHeld kc_hold(const Model& model, const KcOptions& options, double dz_left, double dz_right, double rack,
               const std::vector<KcLoad>& applied = {});

// Throws InputError (at the model file) when the model lacks what a rig needs: the chassis link,
// a left and a right tyre on the axle; std::runtime_error when a rig point does not converge
// (naming the event and the point).
KcReport run_kc(const Model& model, const KcOptions& options);

}  // namespace loopsim
