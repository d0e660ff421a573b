// Lossless codecs: PNG and bilevel PNG (libpng), binary PBM (P4) and PBM + zstd.

#include <csetjmp>
#include <cstring>
#include <memory>
#include <vector>

#include <png.h>
#include <zstd.h>

#include "obscura/io/image_format_codecs.h"
#include "obscura/util/error.h"

// libjpeg and libpng report errors by longjmp. Every function below that calls setjmp
// keeps its C++ state in a heap context created before setjmp and declares no object
// with a destructor after it, so the jump never skips a destructor.

namespace obscura::codec_detail {

// ---------------------------------------------------------------- PNG (libpng)

struct PngContext {
  png_structp png = nullptr;
  png_infop info = nullptr;
  bool writing = false;
  std::string_view input;
  size_t position = 0;
  std::string output;
  std::string message;
  cv::Mat image;
  std::vector<png_bytep> rows;
  ~PngContext() {
    if (!png) return;
    if (writing) {
      png_destroy_write_struct(&png, info ? &info : nullptr);
    } else {
      png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    }
  }
};

void png_on_error(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngContext*>(png_get_error_ptr(png));
  context->message = message;
  png_longjmp(png, 1);
}

void png_on_warning(png_structp, png_const_charp) {}

void png_read_from_memory(png_structp png, png_bytep data, png_size_t length) {
  auto* context = static_cast<PngContext*>(png_get_io_ptr(png));
  if (context->input.size() - context->position < length) {
    png_error(png, "unexpected end of data (truncated file)");
  }
  std::memcpy(data, context->input.data() + context->position, length);
  context->position += length;
}

void png_write_to_memory(png_structp png, png_bytep data, png_size_t length) {
  auto* context = static_cast<PngContext*>(png_get_io_ptr(png));
  context->output.append(reinterpret_cast<const char*>(data), length);
}

void png_flush_nothing(png_structp) {}

cv::Mat decode_png(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  auto context = std::make_unique<PngContext>();
  PngContext* c = context.get();
  c->input = bytes;
  c->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, c, png_on_error, png_on_warning);
  if (!c->png) fail("{}: cannot initialise libpng", name);
  c->info = png_create_info_struct(c->png);
  if (!c->info) fail("{}: cannot initialise libpng", name);
  if (setjmp(png_jmpbuf(c->png))) {
    fail("{}: corrupt PNG ({})", name, c->message);
  }
  png_set_read_fn(c->png, c, png_read_from_memory);
  // Bound ancillary chunks too, so a forged text chunk cannot ask for gigabytes.
  png_set_chunk_malloc_max(c->png, 8u << 20);
  png_read_info(c->png, c->info);
  const png_uint_32 width = png_get_image_width(c->png, c->info);
  const png_uint_32 height = png_get_image_height(c->png, c->info);
  check_pixel_count(width, height, options, name, "PNG");
  const int color_type = png_get_color_type(c->png, c->info);
  const int bit_depth = png_get_bit_depth(c->png, c->info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(c->png);
  if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(c->png);
  if (png_get_valid(c->png, c->info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(c->png);
  if (color_type & PNG_COLOR_MASK_ALPHA || png_get_valid(c->png, c->info, PNG_INFO_tRNS)) {
    png_set_strip_alpha(c->png);
  }
  const bool grey = (color_type & PNG_COLOR_MASK_COLOR) == 0;
  const bool sixteen = bit_depth == 16 && grey && options.keep_16bit;
  if (bit_depth == 16 && !sixteen) png_set_strip_16(c->png);
  if (sixteen) png_set_swap(c->png);  // PNG stores big-endian samples
  if (!grey) png_set_bgr(c->png);
  png_set_interlace_handling(c->png);
  png_read_update_info(c->png, c->info);
  const int channels = png_get_channels(c->png, c->info);
  if ((grey && channels != 1) || (!grey && channels != 3)) {
    fail("{}: unexpected PNG layout ({} channels after conversion)", name, channels);
  }
  c->image.create(static_cast<int>(height), static_cast<int>(width),
                  sixteen ? CV_16UC1 : (grey ? CV_8UC1 : CV_8UC3));
  c->rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) c->rows[y] = c->image.ptr<png_byte>(static_cast<int>(y));
  png_read_image(c->png, c->rows.data());
  png_read_end(c->png, nullptr);
  return std::move(c->image);
}

// Rows of a two-valued image packed to one bit per pixel, most significant bit first;
// `one_is_white` picks PNG's (white = 1) or PBM's (black = 1) convention.
std::vector<unsigned char> pack_bits(const cv::Mat& image, bool one_is_white) {
  const size_t row_bytes = (static_cast<size_t>(image.cols) + 7) / 8;
  std::vector<unsigned char> packed(row_bytes * image.rows, 0);
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* in = image.ptr<unsigned char>(y);
    unsigned char* out = packed.data() + row_bytes * y;
    for (int x = 0; x < image.cols; ++x) {
      if ((in[x] != 0) == one_is_white) out[x >> 3] |= static_cast<unsigned char>(0x80u >> (x & 7));
    }
  }
  return packed;
}

void unpack_bits(const unsigned char* packed, cv::Mat& image, bool one_is_white) {
  const size_t row_bytes = (static_cast<size_t>(image.cols) + 7) / 8;
  const unsigned char one = one_is_white ? 255 : 0;
  const unsigned char zero = one_is_white ? 0 : 255;
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* in = packed + row_bytes * y;
    unsigned char* out = image.ptr<unsigned char>(y);
    for (int x = 0; x < image.cols; ++x) out[x] = (in[x >> 3] & (0x80u >> (x & 7))) ? one : zero;
  }
}

std::string encode_png(const cv::Mat& image, bool bilevel, int compression) {
  auto context = std::make_unique<PngContext>();
  PngContext* c = context.get();
  c->writing = true;
  c->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, c, png_on_error, png_on_warning);
  if (!c->png) fail("cannot initialise libpng");
  c->info = png_create_info_struct(c->png);
  if (!c->info) fail("cannot initialise libpng");
  // Packed rows must exist before setjmp; they live in the context's image.
  if (bilevel) {
    const std::vector<unsigned char> packed = pack_bits(image, /*one_is_white=*/true);
    const int row_bytes = (image.cols + 7) / 8;
    c->image = cv::Mat(image.rows, row_bytes, CV_8UC1);
    std::memcpy(c->image.data, packed.data(), packed.size());
  } else {
    c->image = image.isContinuous() ? image : image.clone();
  }
  c->rows.resize(image.rows);
  for (int y = 0; y < image.rows; ++y) c->rows[y] = c->image.ptr<png_byte>(y);
  if (setjmp(png_jmpbuf(c->png))) {
    fail("PNG encoding failed: {}", c->message);
  }
  png_set_write_fn(c->png, c, png_write_to_memory, png_flush_nothing);
  png_set_compression_level(c->png, compression);
  const int depth = bilevel ? 1 : (image.depth() == CV_16U ? 16 : 8);
  const int color_type = image.channels() == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY;
  png_set_IHDR(c->png, c->info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows),
               depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (bilevel) png_set_filter(c->png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_write_info(c->png, c->info);
  if (color_type == PNG_COLOR_TYPE_RGB) png_set_bgr(c->png);
  if (depth == 16) png_set_swap(c->png);
  png_write_image(c->png, c->rows.data());
  png_write_end(c->png, nullptr);
  return std::move(c->output);
}

// ---------------------------------------------------------------- PBM (P4), PBM + zstd

struct PbmHeader {
  size_t width = 0;
  size_t height = 0;
  size_t size = 0;  // bytes up to and including the single whitespace before the raster
  bool complete = false;  // false: more bytes are needed to finish the header
};

// Parses "P4 <width> <height>" with PBM's whitespace and '#' comments, from at most the
// bytes given; numbers are bounded so that a forged header cannot overflow.
PbmHeader parse_pbm_header(std::string_view bytes, std::string_view name) {
  PbmHeader header;
  if (bytes.size() < 2) return header;
  if (bytes[0] != 'P' || bytes[1] != '4') fail("{}: not a binary PBM (P4) image", name);
  size_t i = 2;
  size_t values[2] = {0, 0};
  for (size_t& value : values) {
    // Whitespace and comments before each number.
    while (true) {
      if (i >= bytes.size()) return header;
      const char ch = bytes[i];
      if (ch == '#') {
        while (i < bytes.size() && bytes[i] != '\n') ++i;
      } else if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\v' || ch == '\f') {
        ++i;
      } else {
        break;
      }
    }
    size_t digits = 0;
    while (i < bytes.size() && bytes[i] >= '0' && bytes[i] <= '9') {
      if (++digits > 9) fail("{}: PBM header has an implausibly large size", name);
      value = value * 10 + static_cast<size_t>(bytes[i] - '0');
      ++i;
    }
    if (i >= bytes.size()) return header;
    if (digits == 0) fail("{}: PBM header is malformed (expected a number)", name);
  }
  const char ch = bytes[i];
  if (!(ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r')) {
    fail("{}: PBM header is malformed (expected whitespace after the height)", name);
  }
  header.width = values[0];
  header.height = values[1];
  header.size = i + 1;
  header.complete = true;
  return header;
}

cv::Mat decode_pbm_raster(std::string_view raster, const PbmHeader& header, std::string_view name) {
  const size_t row_bytes = (header.width + 7) / 8;
  if (raster.size() != row_bytes * header.height) {
    fail("{}: PBM raster has {} bytes, expected {} for {}x{} pixels ({})", name, raster.size(),
         row_bytes * header.height, header.width, header.height,
         raster.size() < row_bytes * header.height ? "truncated" : "trailing data");
  }
  cv::Mat image(static_cast<int>(header.height), static_cast<int>(header.width), CV_8UC1);
  unpack_bits(reinterpret_cast<const unsigned char*>(raster.data()), image, /*one_is_white=*/false);
  return image;
}

cv::Mat decode_pbm(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  const PbmHeader header = parse_pbm_header(bytes.substr(0, 256), name);
  if (!header.complete) fail("{}: truncated PBM header", name);
  check_pixel_count(header.width, header.height, options, name, "PBM");
  return decode_pbm_raster(bytes.substr(header.size), header, name);
}

struct ZstdStream {
  ZSTD_DStream* stream = ZSTD_createDStream();
  ~ZstdStream() { ZSTD_freeDStream(stream); }
};

// Decompresses into `out` until it is full; returns false when the input ends first.
bool zstd_fill(ZSTD_DStream* stream, ZSTD_inBuffer& in, char* out, size_t size, std::string_view name) {
  ZSTD_outBuffer buffer{out, size, 0};
  while (buffer.pos < buffer.size) {
    const size_t before_in = in.pos;
    const size_t before_out = buffer.pos;
    const size_t result = ZSTD_decompressStream(stream, &buffer, &in);
    if (ZSTD_isError(result)) fail("{}: corrupt zstd data ({})", name, ZSTD_getErrorName(result));
    if (result == 0 && buffer.pos < buffer.size) return false;  // frame ended early
    if (in.pos == before_in && buffer.pos == before_out) return false;  // input exhausted
  }
  return true;
}

cv::Mat decode_pbm_zst(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  // Decompress just the header first, so that the size check comes before the raster
  // is allocated (a tiny frame can expand to gigabytes).
  ZstdStream zstd;
  if (!zstd.stream) fail("{}: cannot initialise zstd", name);
  ZSTD_inBuffer in{bytes.data(), bytes.size(), 0};
  std::string head;
  PbmHeader header;
  while (!header.complete) {
    if (head.size() >= 256) fail("{}: PBM header inside the zstd frame is too long", name);
    char next = 0;
    if (!zstd_fill(zstd.stream, in, &next, 1, name)) fail("{}: truncated PBM+zstd data (in the header)", name);
    head.push_back(next);
    header = parse_pbm_header(head, name);
  }
  check_pixel_count(header.width, header.height, options, name, "PBM+zstd");
  const size_t raster_bytes = (header.width + 7) / 8 * header.height;
  std::string raster(raster_bytes, '\0');
  if (!zstd_fill(zstd.stream, in, raster.data(), raster.size(), name)) {
    fail("{}: truncated PBM+zstd data (raster shorter than {}x{} pixels)", name, header.width, header.height);
  }
  // Anything after the raster (more output or unread frames) means a forged or damaged file.
  char extra = 0;
  if (zstd_fill(zstd.stream, in, &extra, 1, name) || in.pos != in.size) {
    fail("{}: PBM+zstd data continue past the {}x{} raster", name, header.width, header.height);
  }
  return decode_pbm_raster(raster, header, name);
}

std::string encode_pbm_zst(const cv::Mat& image, int level) {
  std::string pbm = fmt::format("P4\n{} {}\n", image.cols, image.rows);
  const std::vector<unsigned char> packed = pack_bits(image, /*one_is_white=*/false);
  pbm.append(reinterpret_cast<const char*>(packed.data()), packed.size());
  std::string compressed(ZSTD_compressBound(pbm.size()), '\0');
  const size_t size = ZSTD_compress(compressed.data(), compressed.size(), pbm.data(), pbm.size(), level);
  if (ZSTD_isError(size)) fail("zstd compression failed: {}", ZSTD_getErrorName(size));
  compressed.resize(size);
  return compressed;
}

}  // namespace obscura::codec_detail
