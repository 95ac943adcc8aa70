// PNG files: written with libdeflate, read through libpng; RGBA8 images, row 0 at the top.
#pragma once

#include <string>

#include "render/image.hpp"

namespace loopsim::render {

// compression: deflate level 0-9 (0: stored, 1: fast, what frame sequences use; 9: smallest).
// Throws RenderError.
void write_png(const std::string& path, const Image& image, int compression = 1);
// The same file from an image the caller gives up: its buffer becomes the PNG's rows, so no second
// buffer of its size is made (for one-off images such as figures; a frame sequence reuses the
// encoder's buffer instead).
void write_png(const std::string& path, Image&& image, int compression = 1);
Image read_png(const std::string& path);

}  // namespace loopsim::render
