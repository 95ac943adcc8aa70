// Comparing rendered images (golden tests): the largest channel difference, the number of pixels
// whose largest channel difference exceeds a threshold, and a diff image to look at.
#pragma once

#include <string>

#include "render/image.hpp"

namespace loopsim::render {

struct ImageDifference {
  int max_channel_difference = 0;  // over all pixels and the four channels, 0..255
  long differing_pixels = 0;       // pixels whose largest channel difference > threshold
  long pixels = 0;                 // width · height
  bool identical() const { return max_channel_difference == 0; }
};

// Throws RenderError when the sizes differ.
ImageDifference compare_images(const Image& a, const Image& b, int threshold = 0);

// The difference to look at: pixels beyond the threshold red (brighter for larger differences),
// smaller non-zero differences yellow (amplified ×8), equal pixels a dimmed grey copy of `a`.
Image diff_image(const Image& a, const Image& b, int threshold = 0);
void write_diff_image(const std::string& path, const Image& a, const Image& b, int threshold = 0);

}  // namespace loopsim::render
