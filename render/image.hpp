// An RGBA8 image on the CPU, row 0 at the top (what the renderer reads back, what png_io reads and
// writes, what the plots and the overlay draw into), and the error of the image and render code.
// No GL: loopsim::image (png_io, image_diff, overlay, plot) is built with or without the renderer.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace loopsim::render {

struct RenderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;        // width·height·4, row 0 = top
};

}  // namespace loopsim::render
