// The error contract of the input layer (DESIGN.md §7.7): bad input throws InputError carrying the
// file and line of the offending element, and prints as the compiler-style line
//   FILE:LINE: error: MESSAGE
// Warnings (unknown elements and attributes, degenerate data that is still usable) are collected
// in Diagnostics, reported once each, and turned into errors by the caller's --strict flag.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace loopsim {

struct SourceLocation {
  std::string file;
  int line = 0;  // 1-based; 0 when the problem has no line (a missing file)

  std::string prefix() const {
    return line > 0 ? file + ":" + std::to_string(line) : file;
  }
};

class InputError : public std::runtime_error {
 public:
  InputError(SourceLocation where, const std::string& message)
      : std::runtime_error(where.prefix() + ": error: " + message),
        where_(std::move(where)),
        message_(message) {}
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

struct Diagnostic {
  SourceLocation where;
  std::string message;
  std::string str() const { return where.prefix() + ": warning: " + message; }
};

struct Diagnostics {
  std::vector<Diagnostic> warnings;
  void warn(SourceLocation where, std::string message) {
    warnings.push_back({std::move(where), std::move(message)});
  }
};

}  // namespace loopsim
