// Checks on names read from files: a name ends up in CSV headers, messages and file names, so it
// must be valid UTF-8 without control characters (a newline would split a header or a message).
#pragma once

#include <string>
#include <string_view>
#include <utility>

namespace loopsim {

// Empty when `text` is valid UTF-8 without control characters (U+0000–U+001F, U+007F); otherwise
// what is wrong with it, for a message.
inline std::string text_problem(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      return std::string("contains the control character \\x") + hex[c >> 4] + hex[c & 15] + " at byte " + std::to_string(i);
    }
    if (c < 0x80) {
      ++i;
      continue;
    }
    // The length of the sequence and the smallest code point it may encode (no overlong forms).
    size_t len = 0;
    unsigned long cp = 0, min = 0;
    if ((c & 0xe0) == 0xc0) len = 2, cp = c & 0x1f, min = 0x80;
    else if ((c & 0xf0) == 0xe0) len = 3, cp = c & 0x0f, min = 0x800;
    else if ((c & 0xf8) == 0xf0) len = 4, cp = c & 0x07, min = 0x10000;
    bool ok = len > 0 && i + len <= n;
    for (size_t k = 1; ok && k < len; ++k) {
      ok = (s[i + k] & 0xc0) == 0x80;
      cp = (cp << 6) | (s[i + k] & 0x3f);
    }
    ok = ok && cp >= min && cp <= 0x10ffff && !(cp >= 0xd800 && cp <= 0xdfff);
    if (!ok) return "is not valid UTF-8 (byte " + std::to_string(i) + ")";
    i += len;
  }
  return {};
}

// What yaml-cpp must not be given, as (1-based line, description); line 0 when the text is fine.
//  * A character a YAML 1.2 stream may not contain (§5.1 c-printable: of the ASCII controls only
//    TAB, LF and CR).
//  * A line that begins with ',' outside a flow collection ([...] or {...} across lines): in block
//    context a plain scalar cannot start with a flow indicator (§7.3.3 ns-plain-first), so this is
//    never valid YAML, and yaml-cpp 0.7 loops there without end, allocating gigabytes, when the line
//    is the document's first or less indented than the mapping before it (found by
//    tests/fuzz/fuzz_scene: `,a: b` and ` a: b` + `, d` as scenes hung `loopsim run`).
inline std::pair<int, std::string> yaml_stream_problem(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  int line = 1, flow = 0;  // flow: depth of [ { outside quotes and comments
  bool line_start = true;  // no token on this line yet
  char quote = 0;          // inside '...' or "..."
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '\n') {
      ++line;
      line_start = true;
      continue;
    }
    if ((c < 0x20 && ch != '\t' && ch != '\r') || c == 0x7f)
      return {line, std::string("the control character \\x") + hex[c >> 4] + hex[c & 15] +
                        " is not allowed in YAML (YAML 1.2, section 5.1: only tab, line feed and carriage return)"};
    if (quote) {
      if (ch == '\\' && quote == '"' && i + 1 < text.size() && text[i + 1] != '\n') ++i;
      else if (ch == quote) quote = 0;
      continue;
    }
    if (ch == ' ' || ch == '\t' || ch == '\r') continue;
    const bool first = line_start;
    line_start = false;
    if (ch == '#' && (first || text[i - 1] == ' ' || text[i - 1] == '\t')) {  // a comment: to the line's end
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      if (first) line_start = true;
      continue;
    }
    if (first && ch == ',' && flow == 0)
      return {line, "a line cannot begin with ',' outside [...] or {...} (a flow indicator; YAML 1.2, section 7.3.3)"};
    // A quote opens a quoted scalar only where a token starts; inside a plain scalar it is a character.
    if ((ch == '"' || ch == '\'') && (first || std::string_view(" \t[{,:-?").find(text[i - 1]) != std::string_view::npos))
      quote = ch;
    else if (ch == '[' || ch == '{')
      ++flow;
    else if ((ch == ']' || ch == '}') && flow > 0)
      --flow;
  }
  return {0, {}};
}

}  // namespace loopsim
