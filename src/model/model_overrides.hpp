// Model parameters set from a scene (`model_overrides`, and the same keys through --set/--grid):
// a value of the parsed RobotSpec addressed by element kind, element name and attribute, applied
// before the model is built. The file on disk is never changed.
//
//   model_overrides:
//     antiroll_bar: {front_arb: {stiffness: 90000}}
//     spring_damper: {"*_strut": {stiffness: 31000}}   # a name may be a glob (* and ?): every match
//     tire: {fl: {vertical: {stiffness: 300000}}}      # a tyre's <GROUP ATTR>: GROUP.ATTR
//
// The kinds and their attributes (model_override_attributes()) are checked when the scene is read;
// the names (and a tyre's groups) when the override meets the model: a name or glob that matches no
// element is an InputError at the override's line, naming its key.
#pragma once

#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/spec.hpp"

namespace loopsim {

struct ModelOverride {
  std::string key;              // "antiroll_bar.front_arb.stiffness" (under model_overrides)
  std::string element;          // link | joint | loop | spring_damper | bump_stop | antiroll_bar | tire
  std::string name;             // the element's name, or a glob
  std::string attribute;        // "stiffness", "xyz", or a tyre's "GROUP.ATTR"
  std::vector<double> values;   // one number, or three (xyz, rpy, com, ..._xyz, center)
  std::string text;             // the value as written
  SourceLocation where;         // the key's line, or --set
};

// What one override changed: the names it matched and their values before.
struct AppliedOverride {
  std::string key;
  std::string text;
  SourceLocation where;
  std::vector<std::string> names;
  std::vector<std::vector<double>> previous;  // per name
};

// The element kinds, in documentation order.
const std::vector<std::string>& model_override_elements();
// The attributes of a kind ("" for an unknown kind: empty list). A tyre also takes GROUP.ATTR.
const std::vector<std::string>& model_override_attributes(const std::string& element);
// How many numbers an attribute takes (1 or 3).
int model_override_arity(const std::string& element, const std::string& attribute);

// Applies the overrides in order (a later one wins). Throws InputError at an override's location
// for a name that matches nothing, a tyre group or attribute the tyre does not have, or a value
// out of its range (a negative mass, stiffness, length).
std::vector<AppliedOverride> apply_model_overrides(const std::vector<ModelOverride>& overrides, RobotSpec& spec);

}  // namespace loopsim
