#include "render/image_diff.hpp"

#include <algorithm>
#include <cstdlib>

#include "render/png_io.hpp"

namespace loopsim::render {

namespace {

void check_sizes(const Image& a, const Image& b) {
  const auto valid = [](const Image& i) { return i.rgba.size() == std::size_t(i.width) * i.height * 4; };
  if (!valid(a) || !valid(b)) throw RenderError("compare_images: an image's pixel data does not match its size");
  if (a.width != b.width || a.height != b.height)
    throw RenderError("compare_images: sizes differ, " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                      " and " + std::to_string(b.width) + "x" + std::to_string(b.height));
}

int pixel_difference(const std::uint8_t* p, const std::uint8_t* q) {
  int d = 0;
  for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(int(p[c]) - int(q[c])));
  return d;
}

}  // namespace

ImageDifference compare_images(const Image& a, const Image& b, int threshold) {
  check_sizes(a, b);
  ImageDifference r;
  r.pixels = long(a.width) * a.height;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
    const int d = pixel_difference(&a.rgba[i], &b.rgba[i]);
    r.max_channel_difference = std::max(r.max_channel_difference, d);
    r.differing_pixels += d > threshold;
  }
  return r;
}

Image diff_image(const Image& a, const Image& b, int threshold) {
  check_sizes(a, b);
  Image out;
  out.width = a.width;
  out.height = a.height;
  out.rgba.resize(a.rgba.size());
  for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
    const int d = pixel_difference(&a.rgba[i], &b.rgba[i]);
    std::uint8_t* o = &out.rgba[i];
    if (d > threshold) {
      o[0] = static_cast<std::uint8_t>(std::min(255, 128 + 4 * d));
      o[1] = o[2] = 0;
    } else if (d > 0) {
      o[0] = o[1] = static_cast<std::uint8_t>(std::min(255, 64 + 8 * d));
      o[2] = 0;
    } else {
      const int grey = (int(a.rgba[i]) + int(a.rgba[i + 1]) + int(a.rgba[i + 2])) / 9;  // a third of the mean
      o[0] = o[1] = o[2] = static_cast<std::uint8_t>(grey);
    }
    o[3] = 255;
  }
  return out;
}

void write_diff_image(const std::string& path, const Image& a, const Image& b, int threshold) {
  write_png(path, diff_image(a, b, threshold), 1);
}

}  // namespace loopsim::render
