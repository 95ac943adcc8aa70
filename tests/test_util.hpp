// Helpers shared by the test executables.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "model/model_builder.hpp"
#include "parse/urdf.hpp"

namespace loopsim::test {

// ../shared (or $LOOPSIM_SHARED_DIR): present on developer machines and in CI, absent in a user's
// fresh clone, where the tests that need it skip with a message.
inline std::string shared_dir() {
  if (const char* env = std::getenv("LOOPSIM_SHARED_DIR")) return env;
  return LOOPSIM_SHARED_DIR;
}

#define LOOPSIM_REQUIRE_SHARED(sub)                                                              \
  do {                                                                                           \
    if (!std::filesystem::exists(::loopsim::test::shared_dir() + "/" + (sub)))                   \
      GTEST_SKIP() << "shared folder " << ::loopsim::test::shared_dir() << "/" << (sub)          \
                   << " is absent (set LOOPSIM_SHARED_DIR to run this test)";                    \
  } while (0)

// Whether this loopsim has the renderer (CMake option LOOPSIM_WITH_RENDER): the tests that draw
// frames skip without it, with this message.
inline constexpr bool kRenderBuilt = LOOPSIM_WITH_RENDER;

#define LOOPSIM_REQUIRE_RENDER()                                                                  \
  do {                                                                                           \
    if (!::loopsim::test::kRenderBuilt)                                                          \
      GTEST_SKIP() << "draws frames: this loopsim is built without the renderer (LOOPSIM_WITH_RENDER=OFF)"; \
  } while (0)

inline std::string data(const std::string& name) { return std::string(LOOPSIM_TEST_DATA) + "/" + name; }
inline std::string models(const std::string& name) { return std::string(LOOPSIM_MODELS_DIR) + "/" + name; }

inline RobotSpec parse(const std::string& xml, Diagnostics& d, UrdfOptions o = {}) {
  return parse_urdf_string(xml, "test.urdf", LOOPSIM_TEST_DATA, o, d);
}

inline Model build(const std::string& xml, Diagnostics& d) { return build_model(parse(xml, d), d); }

inline Model build(const std::string& xml) {
  Diagnostics d;
  return build(xml, d);
}

// The 1-based line of the first occurrence of `needle` in `text`.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  if (at == std::string::npos) return -1;
  int line = 1;
  for (size_t i = 0; i < at; ++i) line += text[i] == '\n';
  return line;
}

// A minimal URDF document around `body` (links and joints).
inline std::string robot(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n" + body + "</robot>\n";
}

inline std::string massive_link(const std::string& name, const std::string& extra = "") {
  return "  <link name=\"" + name +
         "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>" +
         extra + "</link>\n";
}

// A whole file as text (empty when it cannot be read).
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// An empty temporary folder named after the test (and the process, so parallel ctest runs of
// different executables never share one).
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("loopsim_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

// Runs the loopsim executable with `args`; stdout, stderr and the exit status.
struct CliRun {
  int status = -1;
  std::string out, err;
};

inline CliRun run_cli(const std::string& args) {
  const auto err_path = std::filesystem::temp_directory_path() / ("loopsim_cli_" + std::to_string(::getpid()) + ".err");
  const std::string cmd = std::string(LOOPSIM_EXE) + " " + args + " 2>" + err_path.string();
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_path);
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  std::filesystem::remove(err_path);
  return r;
}

}  // namespace loopsim::test
