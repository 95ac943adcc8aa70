#include "model/solver_settings.hpp"

#include <array>
#include <utility>

namespace loopsim {

namespace {

template <class E, size_t N>
std::optional<E> by_name(const std::array<std::pair<E, const char*>, N>& table, std::string_view name) {
  for (const auto& [value, n] : table)
    if (name == n) return value;
  return std::nullopt;
}

template <class E, size_t N>
const char* name_of(const std::array<std::pair<E, const char*>, N>& table, E value) {
  for (const auto& [v, n] : table)
    if (v == value) return n;
  return "?";
}

template <class E, size_t N>
std::vector<std::string> names_of(const std::array<std::pair<E, const char*>, N>& table) {
  std::vector<std::string> out;
  for (const auto& entry : table) out.emplace_back(entry.second);
  return out;
}

constexpr std::array<std::pair<Method, const char*>, 4> kMethods{
    {{Method::Mlp, "mlp"}, {Method::Lp, "lp"}, {Method::Baumgarte, "baumgarte"}, {Method::None, "none"}}};
constexpr std::array<std::pair<IntegratorKind, const char*>, 4> kIntegrators{{{IntegratorKind::Rk4, "rk4"},
                                                                              {IntegratorKind::Dopri5, "dopri5"},
                                                                              {IntegratorKind::Abm, "abm"},
                                                                              {IntegratorKind::Implicit, "implicit"}}};
constexpr std::array<std::pair<LinearSolverKind, const char*>, 3> kLinear{{{LinearSolverKind::Augmented, "kkt"},
                                                                           {LinearSolverKind::AugmentedSimplicial, "kkt-simplicial"},
                                                                           {LinearSolverKind::Schur, "schur"}}};

}  // namespace

const char* to_string(Method m) { return name_of(kMethods, m); }
const char* to_string(IntegratorKind k) { return name_of(kIntegrators, k); }
const char* to_string(LinearSolverKind k) { return name_of(kLinear, k); }
std::optional<Method> method_from_name(std::string_view name) { return by_name(kMethods, name); }
std::optional<IntegratorKind> integrator_from_name(std::string_view name) { return by_name(kIntegrators, name); }
std::optional<LinearSolverKind> linear_solver_from_name(std::string_view name) { return by_name(kLinear, name); }
const std::vector<std::string>& method_names() {
  static const auto n = names_of(kMethods);
  return n;
}
const std::vector<std::string>& integrator_names() {
  static const auto n = names_of(kIntegrators);
  return n;
}
const std::vector<std::string>& linear_solver_names() {
  static const auto n = names_of(kLinear);
  return n;
}

}  // namespace loopsim
