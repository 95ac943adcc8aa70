// Effects: the forces a scene asks for, resolved against the model once (DESIGN.md §5). An effect
// the scene does not name is not in this record at all: nothing is looped over or tested for it.
//
// Equations of motion in the Cartesian coordinates (README "Conventions"), per body
//   m ṙ̇ = f,     J' ω̇' + ω' × J' ω' = n',
// so Q = [f (world); n' − ω' × J'ω' (body axes)] and M = diag(m I₃, J') is constant. Every force
// element contributes through virtual work, Q += gᵀ·F with g the gradient (w.r.t. the increments
// (δr, δθ)) of the scalar its force acts along: a joint coordinate for efforts and joint damping,
// the spring length ℓ for spring-dampers (with F = −tension).
#pragma once

#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

struct JointLoad {
  int joint = -1;                                   // index in Model::joints
  double effort = 0.0;                              // constant, when table is empty
  std::vector<std::pair<double, double>> table;     // (t, effort), t increasing
  double at(double t) const;                        // linear interpolation, held outside the table
};

struct Effects {
  bool gravity = false;
  Vec3 g = Vec3::Zero();
  bool springs = false;          // stiffness of the model's spring-dampers
  bool dampers = false;          // damping of the model's spring-dampers
  bool joint_damping = false;    // <dynamics damping> of joints
  std::vector<JointLoad> loads;  // scene loads act whenever listed
  std::vector<int> damped_joints;

  // Energy is conserved when only gravity and springs act.
  bool conservative() const { return !dampers && !joint_damping && loads.empty(); }
};

// Throws InputError at the scene line for a load on an unknown joint or one without a coordinate.
Effects make_effects(const Model& model, const Scene& scene);

// Q (6·nb) at (t, q, v): gyroscopic terms always, then the active effects.
void generalized_forces(const Model& model, const Effects& effects, double t, const VecX& q, const VecX& v, VecX& Q);

double kinetic_energy(const Model& model, const VecX& v);
// Gravity and spring potential of the active effects (zero of gravity at the world origin).
double potential_energy(const Model& model, const Effects& effects, const VecX& q);

}  // namespace loopsim
