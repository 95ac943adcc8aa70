// Model elements that a force element reads and resolves itself (dynamics/force_element.hpp).
//
// The built-in elements of a model file (<spring_damper>, <bump_stop>, <antiroll_bar>, <tire>,
// <driver>) each have a spec record, a Model record, a builder step and a reader entry. An element
// added since goes through one interface instead, so that it lives in one file with its force
// element: a ModelElementKind names its URDF element and its attributes and children (the reader
// checks them, warns about others, and gives every error its line), reads one element into a record
// of its own (ElementSource: the attributes, with the reader's checks), resolves that record
// against the built model's links and joints (the helpers below), and lists the numbers
// `model_overrides` may set. The spec and the Model carry such elements as ModelElementSpec and
// ModelElement: the kind, the name, the line and the kind's record (std::any, read back with as<T>).
// The kinds are registered with their force element in dynamics/force_element_table.cpp; the URDF
// reader and the scene reader look them up there, and this layer knows none of them.
#pragma once

#include <any>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.hpp"
#include "common/math.hpp"

namespace loopsim {

class Model;

// One element of the file, as its kind reads it. Every read is checked: a missing required
// attribute, a number that is not one finite number, or a link the file does not define throws
// InputError at the element's (or child's) line.
class ElementSource {
 public:
  virtual ~ElementSource() = default;
  virtual SourceLocation where() const = 0;
  virtual std::string tag() const = 0;
  virtual bool has(std::string_view attribute) const = 0;
  virtual std::string text(std::string_view attribute) const = 0;              // required, non-empty
  virtual double number(std::string_view attribute) const = 0;                 // required
  virtual double number_or(std::string_view attribute, double fallback) const = 0;
  virtual Vec3 vec3_or(std::string_view attribute, const Vec3& fallback) const = 0;
  virtual std::string link(std::string_view attribute) const = 0;              // required, a link of the file
  virtual std::unique_ptr<ElementSource> child(std::string_view tag) const = 0;  // first such child, or null
};

// What the reader checks on the element: its attributes (besides `name`, which every such element
// has) and its children with theirs.
struct ElementShape {
  struct Child {
    std::string tag;
    std::vector<std::string> attributes;
  };
  std::vector<std::string> attributes;
  std::vector<Child> children;
};

// A number of the kind's spec record that model_overrides may set (KIND.NAME.ATTRIBUTE).
struct ElementNumber {
  std::string attribute;
  int count = 1;              // 1, or 3 for a point
  bool non_negative = false;
};

struct ModelElementSpec;

class ModelElementKind {
 public:
  virtual ~ModelElementKind() = default;
  virtual std::string_view tag() const = 0;              // the URDF element: "joint_spring"
  virtual std::string_view label() const = 0;            // the report's plural: "joint springs"
  virtual ElementShape shape() const = 0;
  // The element into the kind's spec record. Throws InputError at the element's line.
  virtual std::any read(const ElementSource& e) const = 0;
  // The spec record into the kind's Model record, against `model` (its bodies, links and joints
  // are built). Throws InputError at spec.where.
  virtual std::any resolve(const Model& model, const ModelElementSpec& spec) const = 0;
  // The numbers model_overrides may set, and where each is in a spec record of this kind.
  virtual std::vector<ElementNumber> numbers() const { return {}; }
  virtual double* number_in(std::any& /*spec*/, std::string_view /*attribute*/) const { return nullptr; }
};

struct ModelElementSpec {
  const ModelElementKind* kind = nullptr;
  std::string name;
  SourceLocation where;
  std::any data;              // the kind's spec record
  template <class T> const T& as() const { return std::any_cast<const T&>(data); }
};

struct ModelElement {
  const ModelElementKind* kind = nullptr;
  std::string name;
  SourceLocation where;
  std::any data;              // the kind's Model record
  template <class T> const T& as() const { return std::any_cast<const T&>(data); }
};

// For resolve(): a link of the model by name (its index in Model::links), and a moving joint or
// loop with one coordinate (its index in Model::joints); InputError at `where` naming `what`
// otherwise.
int resolve_link(const Model& model, const std::string& name, const SourceLocation& where, const std::string& what);
int resolve_coordinate_joint(const Model& model, const std::string& name, const SourceLocation& where, const std::string& what);

}  // namespace loopsim
