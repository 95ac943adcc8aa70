// PNG files through libpng: RGBA8 images, row 0 at the top.
#pragma once

#include <string>

#include "render/image.hpp"

namespace loopsim::render {

// compression: zlib level 0-9 (1: fast, what frame sequences use). Throws RenderError.
void write_png(const std::string& path, const Image& image, int compression = 1);
Image read_png(const std::string& path);

}  // namespace loopsim::render
