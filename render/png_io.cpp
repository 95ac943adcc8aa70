// PNG files are written by hand around libdeflate (signature, IHDR, one IDAT, IEND; ISO/IEC 15948)
// and read through libpng. libdeflate compresses a whole buffer at once: at level 1 a 640×480
// J-turn frame takes 2.2 ms against zlib's 4.9 ms through libpng, and comes out 13 % smaller
// (93.7 against 108.1 kB), at level 6 as small as zlib's level 6 in 40 % of its time — the encoder
// thread of a frame sequence competes for the two cores with the rasterizer's threads.
//
// libpng reports errors by longjmp. The functions that call libpng between setjmp and the end of
// the work (read_header, read_rows) hold only trivially destructible locals, so the jump skips no
// destructor; C++ objects live in the callers.
#include "render/png_io.hpp"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

#include <libdeflate.h>
#include <png.h>

#include <array>
#include <cstdint>
#include <vector>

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

// A PNG stream in memory: chunks appended with their length and CRC-32. Its buffer is not
// value-initialized: a chunk reserves libdeflate's bound (about the size of the raw image) and
// only the bytes written are ever touched — zero-filling the bound cost a plot's process 1.5 ms of
// page faults and memset for the 50 kB it used.
class PngStream {
 public:
  void signature() {
    static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    std::memcpy(grow(8), kSignature, 8);
  }
  // Reserves room for a chunk of up to n data bytes and returns where they go; end_chunk(type, m)
  // then closes it with the m bytes actually written.
  std::uint8_t* begin_chunk(std::size_t n) {
    start_ = size_;
    grow(8 + n + 4);
    return data_.get() + start_ + 8;
  }
  void end_chunk(const char type[4], std::size_t m) {
    std::uint8_t* head = data_.get() + start_;
    put32(head, static_cast<std::uint32_t>(m));
    std::memcpy(head + 4, type, 4);
    put32(head + 8 + m, static_cast<std::uint32_t>(libdeflate_crc32(0, head + 4, 4 + m)));
    size_ = start_ + 8 + m + 4;
  }
  void chunk(const char type[4], const std::uint8_t* data, std::size_t n) {
    std::uint8_t* at = begin_chunk(n);
    if (n) std::memcpy(at, data, n);
    end_chunk(type, n);
  }
  const std::uint8_t* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  void clear() { size_ = 0; }

  static void put32(std::uint8_t* p, std::uint32_t v) {
    p[0] = std::uint8_t(v >> 24), p[1] = std::uint8_t(v >> 16), p[2] = std::uint8_t(v >> 8), p[3] = std::uint8_t(v);
  }

 private:
  std::unique_ptr<std::uint8_t[]> data_;
  std::size_t size_ = 0, capacity_ = 0, start_ = 0;
  // n more bytes at the end (contents indeterminate); where they start.
  std::uint8_t* grow(std::size_t n) {
    if (size_ + n > capacity_) {
      const std::size_t capacity = std::max(size_ + n, 2 * capacity_);
      std::unique_ptr<std::uint8_t[]> bigger(new std::uint8_t[capacity]);  // default-initialized: untouched
      if (size_) std::memcpy(bigger.get(), data_.get(), size_);
      data_ = std::move(bigger);
      capacity_ = capacity;
    }
    std::uint8_t* at = data_.get() + size_;
    size_ += n;
    return at;
  }
};

// Per thread (a frame sequence encodes on one thread): the compressors by level, the filtered rows
// and the stream, kept from one frame to the next.
struct Encoder {
  std::array<libdeflate_compressor*, 10> compressors{};
  std::vector<std::uint8_t> raw;
  PngStream png;
  Encoder() = default;
  Encoder(const Encoder&) = delete;
  Encoder& operator=(const Encoder&) = delete;
  ~Encoder() {
    for (libdeflate_compressor* c : compressors)
      if (c) libdeflate_free_compressor(c);
  }
  libdeflate_compressor* compressor(int level) {
    if (!compressors[level]) compressors[level] = libdeflate_alloc_compressor(level);
    return compressors[level];
  }
};

// An opaque image (every alpha 255, as the renderer's frames and the figures are) is written as
// RGB: a quarter less to compress, and it reads back as the same RGBA.
bool is_opaque(const Image& image) {
  for (std::size_t k = 3; k < image.rgba.size(); k += 4)
    if (image.rgba[k] != 255) return false;
  return true;
}

// The PNG's filtered rows (filter type 0, unfiltered: on rendered frames the Sub and Up filters
// compress no better at level 1 and cost more), each a 0 byte then the row's RGB or RGBA.
void filtered_rows(const Image& image, bool opaque, std::vector<std::uint8_t>& raw) {
  const std::size_t w = std::size_t(image.width), h = std::size_t(image.height), row = 1 + (opaque ? 3 : 4) * w;
  raw.resize(row * h);
  for (std::size_t y = 0; y < h; ++y) {
    std::uint8_t* out = raw.data() + y * row;
    const std::uint8_t* in = image.rgba.data() + y * w * 4;
    *out++ = 0;
    if (opaque)
      for (std::size_t x = 0; x < w; ++x, out += 3, in += 4) out[0] = in[0], out[1] = in[1], out[2] = in[2];
    else
      std::memcpy(out, in, w * 4);
  }
}

// The same rows made in the image's own buffer, which then holds them: no second buffer of the
// image's size to allocate and fault in (a figure's 3 MB). RGB rows are shorter than the RGBA
// ones they come from, so they are written forwards: a pixel is read before its own bytes are
// written over, and its three bytes end before the next pixel starts (row y, pixel x goes to
// y(1 + 3w) + 1 + 3x from 4(wy + x)). RGBA rows are one byte longer each, so the buffer grows by
// h bytes and the rows move backwards, from the last.
void filter_in_place(Image& image, bool opaque) {
  std::vector<std::uint8_t>& b = image.rgba;
  const std::size_t w = std::size_t(image.width), h = std::size_t(image.height);
  if (opaque) {
    std::uint8_t* out = b.data();
    const std::uint8_t* in = b.data();
    for (std::size_t y = 0; y < h; ++y) {
      for (std::size_t x = 0; x < w; ++x, in += 4) {
        const std::uint8_t r = in[0], g = in[1], bl = in[2];
        if (x == 0) *out++ = 0;
        out[0] = r, out[1] = g, out[2] = bl;
        out += 3;
      }
    }
    b.resize(h * (1 + 3 * w));
    return;
  }
  b.resize(h * (1 + 4 * w));
  for (std::size_t y = h; y-- > 0;) {
    std::memmove(b.data() + y * (1 + 4 * w) + 1, b.data() + y * 4 * w, 4 * w);
    b[y * (1 + 4 * w)] = 0;
  }
}

// The PNG of an image whose filtered rows are `raw` (false: out of memory in libdeflate).
bool encode_png(Encoder& e, int width, int height, bool opaque, const std::vector<std::uint8_t>& raw, int level) {
  libdeflate_compressor* c = e.compressor(level);
  if (!c) return false;
  PngStream& png = e.png;
  png.clear();
  png.signature();
  std::uint8_t ihdr[13];
  PngStream::put32(ihdr, static_cast<std::uint32_t>(width));
  PngStream::put32(ihdr + 4, static_cast<std::uint32_t>(height));
  ihdr[8] = 8;                  // bit depth
  ihdr[9] = opaque ? 2 : 6;     // colour type: RGB, RGBA
  ihdr[10] = ihdr[11] = ihdr[12] = 0;  // deflate, adaptive filtering (type 0 on every row), no interlace
  png.chunk("IHDR", ihdr, sizeof ihdr);
  const std::size_t bound = libdeflate_zlib_compress_bound(c, raw.size());
  std::uint8_t* idat = png.begin_chunk(bound);
  const std::size_t n = libdeflate_zlib_compress(c, raw.data(), raw.size(), idat, bound);
  if (n == 0) return false;  // cannot happen within the bound
  png.end_chunk("IDAT", n);
  png.chunk("IEND", nullptr, 0);
  return true;
}

RenderError png_error(const std::string& path, const std::string& why) {
  return RenderError("cannot write PNG '" + path + "': " + why);
}

void check_image(const std::string& path, const Image& image, int compression) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != std::size_t(image.width) * image.height * 4)
    throw png_error(path, "the image is empty or its size does not match width x height x 4");
  if (compression < 0 || compression > 9) throw png_error(path, "compression must be 0..9");
}

void write_stream(const std::string& path, const PngStream& png) {
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) throw png_error(path, std::strerror(errno));
  const bool written = std::fwrite(png.data(), 1, png.size(), f.get()) == png.size();
  const int write_errno = errno;
  const bool flushed = written && std::fflush(f.get()) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f.release()) == 0;
  if (!written) throw png_error(path, std::strerror(write_errno));
  if (!flushed || !closed) throw png_error(path, std::strerror(flushed ? errno : flush_errno));
}

Encoder& thread_encoder() {
  thread_local Encoder encoder;
  return encoder;
}

}  // namespace

void write_png(const std::string& path, const Image& image, int compression) {
  check_image(path, image, compression);
  Encoder& encoder = thread_encoder();
  const bool opaque = is_opaque(image);
  filtered_rows(image, opaque, encoder.raw);
  if (!encode_png(encoder, image.width, image.height, opaque, encoder.raw, compression)) throw png_error(path, "out of memory");
  write_stream(path, encoder.png);
}

void write_png(const std::string& path, Image&& image, int compression) {
  check_image(path, image, compression);
  Encoder& encoder = thread_encoder();
  const bool opaque = is_opaque(image);
  Image own = std::move(image);
  filter_in_place(own, opaque);
  if (!encode_png(encoder, own.width, own.height, opaque, own.rgba, compression)) throw png_error(path, "out of memory");
  write_stream(path, encoder.png);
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
