// Text drawn on the CPU into a read-back image (frame overlays such as "t = 1.23 s"), with a
// built-in 5×7 bitmap font (descenders one row lower): printable ASCII, letters in both cases,
// digits and punctuation; characters outside it are drawn as '?'.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "render/image.hpp"

namespace loopsim::render {

// Glyph cell in font pixels: 5 wide plus 1 of spacing, 8 high (7 + descender) plus 1 of spacing.
inline constexpr int kGlyphAdvance = 6, kLineAdvance = 9, kGlyphWidth = 5, kGlyphHeight = 8;

struct TextSize {
  int width = 0, height = 0;  // pixels, without the trailing spacing column
};

// The box draw_text covers at this scale ('\n' starts a new line).
TextSize text_size(const std::string& text, int scale = 1);

// Draws `text` with its top-left corner at column x, row y (row 0 = top), each font pixel a
// scale × scale block blended with rgba's alpha; clipped to the image.
void draw_text(Image& image, int x, int y, const std::string& text, const std::array<std::uint8_t, 4>& rgba,
               int scale = 1);

// A filled rectangle (e.g. a legibility box behind text), blended and clipped the same way.
void fill_rect(Image& image, int x, int y, int width, int height, const std::array<std::uint8_t, 4>& rgba);

}  // namespace loopsim::render
