// Force elements between body points, one effect each (DESIGN.md §5): spring-dampers (springs,
// dampers), bump stops (bumpstops) and anti-roll bars (antiroll). Each adds its generalized forces
// to Q by virtual work and has a potential for the energy balance; effects.cpp calls only the
// ones the scene names.
//
//  * spring-damper: tension T = k (ℓ − ℓ₀) + c ℓ̇ / (1 + d |ℓ̇|) along ℓ = |P_j − P_i| (d = 0:
//    linear damping; d > 0: the degressive law of vehicle dampers), force −T along ∂ℓ/∂x.
//  * bump stop: T = k (ℓ − ℓ_max) above ℓ_max, k (ℓ − ℓ_min) below ℓ_min, zero between (a
//    compressive force when ℓ < ℓ_min, a tensile one when ℓ > ℓ_max); potential ½ k·excess².
//  * anti-roll bar: with h = u·(P − O), u the frame link's z axis and O its origin (world), and
//    Δ = h_L − h_R − Δ₀ (Δ₀ at the file's zero pose), the potential V = ½ k Δ²; the force is
//    −k Δ ∂Δ/∂x, i.e. the pair ∓kΔ u on the left and right points plus its reaction (force and
//    moment) on the frame body: the bar's torsion, without bodies of its own.
#pragma once

#include <vector>

#include "model/model.hpp"

namespace loopsim {

void add_spring_damper_forces(const Model& model, bool springs, bool dampers, const VecX& q, const VecX& v, VecX& Q);
double spring_potential(const Model& model, const VecX& q);

void add_bump_stop_forces(const Model& model, const VecX& q, VecX& Q);
double bump_stop_potential(const Model& model, const VecX& q);

// h_L − h_R of a bar at q (m); `offsets` holds its value at the zero pose per bar (Δ₀).
double antiroll_height_difference(const AntiRollBar& bar, const VecX& q);
void add_antiroll_forces(const Model& model, const std::vector<double>& offsets, const VecX& q, VecX& Q);
double antiroll_potential(const Model& model, const std::vector<double>& offsets, const VecX& q);

}  // namespace loopsim
