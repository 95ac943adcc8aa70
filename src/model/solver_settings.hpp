// The solver's choices as types: parsed from their names once, where a scene is read
// (parse/scene_yaml.cpp), and named again only where a person reads them (summary.json, reports).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace loopsim {

// How the constraints are kept: the modified local parametrization (Eqs. 17, 21, 23), the classic
// local parametrization (17-a, 21-a), Baumgarte stabilization, or nothing (drift measured).
enum class Method { Mlp, Lp, Baumgarte, None };
enum class IntegratorKind { Rk4, Dopri5, Abm, Implicit };
// The KKT factorization (solver/kkt.hpp): the augmented system in its fixed elimination order,
// factored by the block LDLᵀ ("kkt") or by Eigen's SimplicialLDLT ("kkt-simplicial", the same
// factorization entry by entry: kept to compare against), or the Schur complement ("schur").
enum class LinearSolverKind { Augmented, AugmentedSimplicial, Schur };

const char* to_string(Method m);
const char* to_string(IntegratorKind k);
const char* to_string(LinearSolverKind k);  // "kkt" | "kkt-simplicial" | "schur"

// By name; nullopt for a name that is none of them.
std::optional<Method> method_from_name(std::string_view name);
std::optional<IntegratorKind> integrator_from_name(std::string_view name);
std::optional<LinearSolverKind> linear_solver_from_name(std::string_view name);

// Every name, in the order messages list them.
const std::vector<std::string>& method_names();
const std::vector<std::string>& integrator_names();
const std::vector<std::string>& linear_solver_names();

// rk4 and implicit take solver.step as their step; dopri5 and abm control theirs.
inline bool is_fixed_step(IntegratorKind k) { return k == IntegratorKind::Rk4 || k == IntegratorKind::Implicit; }

}  // namespace loopsim
