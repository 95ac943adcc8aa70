// The force-element table (dynamics/force_element.hpp): the scene reader knows exactly the
// registered names, and an effect the scene does not list is not made and adds nothing.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/force_elements.hpp"
#include "dynamics/kinematics.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

std::vector<std::string> registered_names() {
  std::vector<std::string> names;
  for (const ForceElementEntry& row : force_element_table()) {
    EXPECT_NE(row.element, nullptr);
    if (!row.name.empty()) names.emplace_back(row.name);
  }
  return names;
}

TEST(ForceElementTable, KnownEffectsAreTheRegisteredNames) {
  const std::vector<std::string> names = registered_names();
  EXPECT_EQ(known_effects(), names);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "a name registered twice";
  // The reader's error lists them, in the table's order.
  std::string joined;
  for (const std::string& n : names) joined += (joined.empty() ? "" : ", ") + n;
  try {
    parse_scene_string("model: m.urdf\neffects: [gravity, no_such_effect]\n", "t.yaml", "/d");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown effect 'no_such_effect' in 'effects[1]' (known: " + joined + ")"), std::string::npos)
        << e.what();
  }
  // Every element of the table is evaluated once, in its order.
  std::set<const ForceElement*> distinct;
  for (const ForceElementEntry& row : force_element_table()) distinct.insert(row.element);
  EXPECT_EQ(force_elements_in_order().size(), distinct.size());
}

TEST(ForceElementTable, AnUnlistedEffectIsNotMade) {
  Diagnostics d;
  const Model m = load_model(test::models("vehicle/vehicle_18.urdf"), {}, d);
  ASSERT_FALSE(m.spring_dampers.empty());
  ASSERT_FALSE(m.bump_stops.empty());
  ASSERT_FALSE(m.antiroll_bars.empty());
  ASSERT_FALSE(m.tires.empty());
  Scene s;
  s.file = s.name = "test";
  s.gravity = Vec3(0, 0, -9.81);
  s.effects = std::vector<std::string>{"springs"};
  const Effects e = make_effects(m, s);
  EXPECT_TRUE(e.springs);
  EXPECT_FALSE(e.gravity || e.dampers || e.joint_damping || e.bumpstops || e.antiroll || e.steering);
  EXPECT_TRUE(e.antiroll_offsets.empty());
  EXPECT_TRUE(e.damped_joints.empty());
  EXPECT_TRUE(e.loads.empty());
  EXPECT_FALSE(e.tires.has_value());
  EXPECT_FALSE(e.speed_control.has_value());
  EXPECT_FALSE(e.aero.has_value());
  EXPECT_EQ(e.aux_size(), 0);
  EXPECT_TRUE(e.conservative());
  // Of the named elements only the spring-dampers are active (the drivers' motion, a row without a
  // name, is made always).
  const ForceElement* springs = nullptr;
  for (const ForceElementEntry& row : force_element_table()) {
    if (row.name == "springs") springs = row.element;
    if (!row.name.empty() && row.element != springs) {
      EXPECT_FALSE(row.element->active(e)) << row.name;
    }
  }
  ASSERT_NE(springs, nullptr);
  EXPECT_TRUE(springs->active(e));
  // Q is the gyroscopic terms (zero at v = 0) plus the springs' forces, nothing else.
  const VecX q = forward_kinematics(m, {}), v = VecX::Zero(m.ngc());
  VecX Q, expected = VecX::Zero(m.ngc());
  generalized_forces(m, e, 0.0, q, v, VecX(), Q);
  add_spring_damper_forces(m, true, false, q, v, expected);
  EXPECT_EQ(Q, expected);
  EXPECT_EQ(potential_energy(m, e, q), spring_potential(m, q));

  // With `effects` omitted: every element the model defines, plus gravity; no scene-side one.
  Scene all = s;
  all.effects.reset();
  const Effects d_all = make_effects(m, all);
  EXPECT_TRUE(d_all.gravity && d_all.springs && d_all.dampers && d_all.bumpstops && d_all.antiroll && d_all.tires.has_value());
  EXPECT_FALSE(d_all.steering || d_all.speed_control.has_value() || d_all.aero.has_value());
}

}  // namespace
}  // namespace loopsim
