// libFuzzer target: the scene reader on arbitrary bytes, and `--set` overrides on a valid scene
// (the input's lines are the overrides). Bad input must end in an InputError; anything else is a
// finding (see fuzz_urdf.cpp).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "parse/scene_yaml.hpp"

namespace {
const char* kBase =
    "model: m.urdf\nduration: 1.0\ngravity: [0, 0, -9.81]\neffects: [gravity]\n"
    "solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-6}\noutputs: {every: 0.01, joints: all}\n";
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // The first byte chooses: the bytes as a scene file, or their lines as --set overrides.
  if (size > 0 && (data[0] & 1)) {
    try {
      (void)loopsim::parse_scene_string(text.substr(1), "fuzz.yaml", "/nonexistent-fuzz-dir");
    } catch (const loopsim::InputError&) {
    }
  } else {
    std::vector<std::string> overrides;
    std::istringstream lines(size ? text.substr(1) : text);
    for (std::string line; std::getline(lines, line);) overrides.push_back(line);
    try {
      (void)loopsim::parse_scene_string(kBase, "fuzz.yaml", "/nonexistent-fuzz-dir", overrides);
    } catch (const loopsim::InputError&) {
    }
  }
  return 0;
}
