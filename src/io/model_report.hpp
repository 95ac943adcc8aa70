// The model report `loopsim check` prints (the paper's Table 1 and what a user needs to trust a
// model: Grübler's count against the rank of Φ_q, the zero pose, every redundant row by name), as
// data and as JSON. The CLI prints it; the Python module returns it as a dict.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "model/model.hpp"
#include "solver/mobility.hpp"

namespace loopsim {

// Constraint rows grouped by joint type, in the order the types first occur (revolute and
// continuous together; couplings, mimics and drivers after the joints).
struct TypeCount {
  int count = 0, rows_each = 0, loops = 0;
};
std::vector<std::pair<std::string, TypeCount>> constraints_by_type(const Model& model);

// Meshes named by absolute or file:// paths (link, path as written): the model reads files outside
// its folder and packages, which a user should see before running a model from elsewhere.
std::vector<std::pair<std::string, std::string>> absolute_meshes(const Model& model);

// The base: floating when a floating joint from a world link was added (--floating-base), and the
// link the base attaches to.
struct BaseReport {
  bool floating = false;
  std::string root_link;
};
BaseReport base_report(const Model& model);

// Where a loop closure came from: the element (spelling) as a user reads it.
std::string spelling_label(const Joint& joint);

// The model's force elements by kind, the built-in ones and those read by their kinds
// (dynamics/force_element.hpp): (JSON key, label as the report prints it, count), every kind listed.
struct ElementCount {
  std::string key, label;
  size_t count = 0;
};
std::vector<ElementCount> force_element_counts(const Model& model);

// The whole report as one JSON object (`loopsim check --json`), warnings included.
std::string model_report_json(const Model& model, const MobilityReport& report, const Diagnostics& diagnostics);

}  // namespace loopsim
