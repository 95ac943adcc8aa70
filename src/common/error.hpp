// The error contract of the input layer (DESIGN.md §7.7): bad input throws InputError carrying the
// file and line of the offending element, and prints as the compiler-style line
//   FILE:LINE: error: MESSAGE
// Warnings (unknown elements and attributes, degenerate data that is still usable) are collected
// in Diagnostics, reported once each, and turned into errors by the caller's --strict flag.
// Where there is no line (a missing file, the output folder) LINE is 0; a command-line option
// without a file stands in for FILE (`--set:0: error: ...`). Messages are kept on one line: control
// characters in them (a name or path echoed back) are escaped.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace loopsim {

struct SourceLocation {
  std::string file;
  int line = 0;  // 1-based; 0 when the problem has no line (a missing file)

  std::string prefix() const { return one_line(file) + ":" + std::to_string(line); }

  // Text with control characters escaped (\n, \t, \xHH), so that a message stays one line.
  static std::string one_line(const std::string& text) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '\n')
        out += "\\n";
      else if (c == '\t')
        out += "\\t";
      else if (u < 0x20 || u == 0x7f)
        out += std::string("\\x") + hex[u >> 4] + hex[u & 15];
      else
        out += c;
    }
    return out;
  }
};

class InputError : public std::runtime_error {
 public:
  InputError(SourceLocation where, const std::string& message)
      : std::runtime_error(where.prefix() + ": error: " + SourceLocation::one_line(message)),
        where_(std::move(where)),
        message_(message) {}
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

// A write that failed (full disk, read-only or vanished folder), or a value that must not be
// written (not finite): the run stops with exit 1, naming the file or the quantity.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Diagnostic {
  SourceLocation where;
  std::string message;
  std::string str() const { return where.prefix() + ": warning: " + SourceLocation::one_line(message); }
};

struct Diagnostics {
  std::vector<Diagnostic> warnings;
  void warn(SourceLocation where, std::string message) {
    warnings.push_back({std::move(where), std::move(message)});
  }
};

}  // namespace loopsim
