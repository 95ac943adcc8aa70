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

}  // namespace loopsim
