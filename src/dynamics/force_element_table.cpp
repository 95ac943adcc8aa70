// The registered force elements (force_element.hpp): one row per effect name, in the order the
// scene reader lists the names, and one function per element returning its instance (defined in
// the element's own .cpp; referenced here, so the linker keeps it in the static library).
#include <algorithm>
#include <array>

#include "dynamics/force_element.hpp"

namespace loopsim {

const ForceElement& gravity_element();        // effects.cpp
const ForceElement& spring_damper_element();  // spring_dampers.cpp
const ForceElement& joint_damping_element();  // effects.cpp
const ForceElement& antiroll_bar_element();   // antiroll_bars.cpp
const ForceElement& bump_stop_element();      // bump_stops.cpp
const ForceElement& scene_loads_element();    // effects.cpp
const ForceElement& tire_element();           // vehicle/tires.cpp
const ForceElement& steering_element();       // vehicle/vehicle_control.cpp
const ForceElement& speed_control_element();  // vehicle/vehicle_control.cpp
const ForceElement& aero_element();           // vehicle/vehicle_control.cpp
const ForceElement& driver_motions_element(); // effects.cpp
const ForceElement& joint_spring_element();   // joint_springs.cpp
const ModelElementKind& joint_spring_kind();  // joint_springs.cpp

std::span<const ForceElementEntry> force_element_table() {
  // order: gravity, spring-dampers, bump stops, anti-roll bars, tyres, speed control, aero, scene
  // loads, joint damping (the order they were added into Q before this table); steering and the
  // drivers add nothing. make_effects goes down the rows: the loads after the model's elements
  // and before the tyres, the drivers' motion before steering (which writes the rack's profile)
  // and speed control.
  static const std::array<ForceElementEntry, 13> table = {{
      {"gravity", &gravity_element(), 0},
      {"springs", &spring_damper_element(), 1},
      {"dampers", &spring_damper_element(), 1},
      {"joint_damping", &joint_damping_element(), 8},
      {"antiroll", &antiroll_bar_element(), 3},
      {"bumpstops", &bump_stop_element(), 2},
      {"", &scene_loads_element(), 7},
      {"tires", &tire_element(), 4},
      {"", &driver_motions_element(), 10},
      {"steering", &steering_element(), 9},
      {"speed_control", &speed_control_element(), 5},
      {"aero", &aero_element(), 6},
      {"joint_springs", &joint_spring_element(), 11, &joint_spring_kind()},
  }};
  return table;
}

std::vector<const ModelElementKind*> model_element_kinds() {
  std::vector<const ModelElementKind*> out;
  for (const ForceElementEntry& r : force_element_table())
    if (r.model_element && std::find(out.begin(), out.end(), r.model_element) == out.end()) out.push_back(r.model_element);
  return out;
}

const ModelElementKind* find_model_element_kind(std::string_view tag) {
  for (const ForceElementEntry& r : force_element_table())
    if (r.model_element && r.model_element->tag() == tag) return r.model_element;
  return nullptr;
}

std::span<const ForceElement* const> force_elements_in_order() {
  static const std::vector<const ForceElement*> ordered = [] {
    std::vector<ForceElementEntry> rows(force_element_table().begin(), force_element_table().end());
    std::stable_sort(rows.begin(), rows.end(), [](const ForceElementEntry& a, const ForceElementEntry& b) { return a.order < b.order; });
    std::vector<const ForceElement*> out;
    for (const ForceElementEntry& r : rows)
      if (out.empty() || out.back() != r.element) out.push_back(r.element);
    return out;
  }();
  return ordered;
}

}  // namespace loopsim
