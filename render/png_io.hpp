// PNG files: written with libdeflate, read through libpng; RGBA8 images, row 0 at the top.
#pragma once

#include <string>

#include "render/image.hpp"

namespace loopsim::render {

// compression: deflate level 0-9 (0: stored, 1: fast, what frame sequences use; 9: smallest).
// Throws RenderError.
void write_png(const std::string& path, const Image& image, int compression = 1);
Image read_png(const std::string& path);

}  // namespace loopsim::render
