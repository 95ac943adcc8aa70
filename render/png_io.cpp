// libpng reports errors by longjmp. The functions that call libpng between setjmp and the end of
// the work (write_rows, read_header, read_rows) hold only trivially destructible locals, so the
// jump skips no destructor; C++ objects live in the callers.
#include "render/png_io.hpp"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

#include <png.h>

namespace loopsim::render {

namespace {

struct ErrorState {
  char message[256] = "unknown libpng error";
};

void on_error(png_structp png, png_const_charp msg) {
  auto* e = static_cast<ErrorState*>(png_get_error_ptr(png));
  std::snprintf(e->message, sizeof e->message, "%s", msg ? msg : "libpng error");
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Returns false after a libpng error (message in the error state).
bool write_rows(png_structp png, png_infop info, std::FILE* f, const Image& image, int level) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, f);
  png_set_compression_level(png, level);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  // An opaque image (every alpha 255, as the renderer's frames are) is written as RGB: a quarter
  // less for zlib to compress, and it reads back as the same RGBA.
  bool opaque = true;
  for (std::size_t k = 3; k < image.rgba.size() && opaque; k += 4) opaque = image.rgba[k] == 255;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (opaque) png_set_filler(png, 0, PNG_FILLER_AFTER);  // rows stay RGBA in memory; libpng drops the 4th byte
  const std::size_t stride = std::size_t(image.width) * 4;
  for (int y = 0; y < image.height; ++y) png_write_row(png, image.rgba.data() + std::size_t(y) * stride);
  png_write_end(png, nullptr);
  return true;
}

struct Header {
  png_uint_32 width = 0, height = 0;
  int passes = 1;
  std::size_t rowbytes = 0;
};

// Reads the header and sets up the conversion of every colour type and depth to RGBA8.
bool read_header(png_structp png, png_infop info, std::FILE* f, Header* h) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, f);
  png_read_info(png, info);
  int depth = 0, color = 0, interlace = 0;
  png_get_IHDR(png, info, &h->width, &h->height, &depth, &color, &interlace, nullptr, nullptr);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_strip_16(png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (!(color & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS))
    png_set_filler(png, 0xff, PNG_FILLER_AFTER);
  h->passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  h->rowbytes = png_get_rowbytes(png, info);
  return true;
}

bool read_rows(png_structp png, png_infop info, const Header* h, std::uint8_t* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  for (int pass = 0; pass < h->passes; ++pass)
    for (png_uint_32 y = 0; y < h->height; ++y) png_read_row(png, out + std::size_t(y) * h->rowbytes, nullptr);
  png_read_end(png, info);
  return true;
}

}  // namespace

void write_png(const std::string& path, const Image& image, int compression) {
  const auto fail = [&](const std::string& why) { return RenderError("cannot write PNG '" + path + "': " + why); };
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != std::size_t(image.width) * image.height * 4)
    throw fail("the image is empty or its size does not match width x height x 4");
  if (compression < 0 || compression > 9) throw fail("compression must be 0..9");
  char buffer[1 << 16];  // before f: it must outlive the FILE
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) throw fail(std::strerror(errno));
  std::setvbuf(f.get(), buffer, _IOFBF, sizeof buffer);
  ErrorState err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw fail("out of memory");
  }
  const bool ok = write_rows(png, info, f.get(), image, compression);
  png_destroy_write_struct(&png, &info);
  const bool flushed = std::fflush(f.get()) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f.release()) == 0;
  if (!ok) throw fail(err.message);
  if (!flushed || !closed) throw fail(std::strerror(flush_errno));
}

Image read_png(const std::string& path) {
  const auto fail = [&](const std::string& why) { return RenderError("cannot read PNG '" + path + "': " + why); };
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw fail(std::strerror(errno));
  unsigned char signature[8] = {};
  if (std::fread(signature, 1, 8, f.get()) != 8 || png_sig_cmp(signature, 0, 8) != 0) throw fail("not a PNG file");
  ErrorState err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw fail("out of memory");
  }
  png_set_sig_bytes(png, 8);
  Header h;
  Image image;
  bool ok = read_header(png, info, f.get(), &h);
  if (ok && h.rowbytes != std::size_t(h.width) * 4) {
    std::snprintf(err.message, sizeof err.message, "unsupported layout (%zu bytes per row for %u pixels)",
                  h.rowbytes, static_cast<unsigned>(h.width));
    ok = false;
  }
  if (ok) {
    image.width = static_cast<int>(h.width);
    image.height = static_cast<int>(h.height);
    image.rgba.assign(std::size_t(h.width) * h.height * 4, 0);
    ok = read_rows(png, info, &h, image.rgba.data());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw fail(err.message);
  return image;
}

}  // namespace loopsim::render
