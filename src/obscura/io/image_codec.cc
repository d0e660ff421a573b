#include "obscura/io/image_codec.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <jpeglib.h>
#include <jerror.h>
#include <png.h>
#include <zstd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

// libjpeg and libpng report errors by longjmp. Every function below that calls setjmp
// keeps its C++ state in a heap context created before setjmp and declares no object
// with a destructor after it, so the jump never skips a destructor.

namespace obscura {
namespace {

constexpr unsigned char kZstdMagic[4] = {0x28, 0xB5, 0x2F, 0xFD};

bool starts_with(std::string_view bytes, const void* prefix, size_t size) {
  return bytes.size() >= size && std::memcmp(bytes.data(), prefix, size) == 0;
}

bool is_jpeg(std::string_view bytes) {
  const unsigned char soi[3] = {0xFF, 0xD8, 0xFF};
  return starts_with(bytes, soi, 3);
}
bool is_png(std::string_view bytes) {
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return starts_with(bytes, signature, 8);
}
bool is_pbm(std::string_view bytes) { return starts_with(bytes, "P4", 2); }
bool is_zstd(std::string_view bytes) { return starts_with(bytes, kZstdMagic, 4); }

void check_pixel_count(size_t width, size_t height, const DecodeOptions& options,
                       std::string_view name, std::string_view what) {
  if (width == 0 || height == 0) fail("{}: {} header gives an empty image ({}x{})", name, what, width, height);
  // Division, not multiplication: a forged header must not overflow the check.
  if (width > options.max_pixels / height || width > static_cast<size_t>(INT32_MAX) ||
      height > static_cast<size_t>(INT32_MAX)) {
    throw PixelLimitError(fmt::format("{}: {} header claims {}x{} pixels, more than the limit of {} pixels", name,
                                      what, width, height, options.max_pixels));
  }
}

// ---------------------------------------------------------------- JPEG (libjpeg-turbo)

struct JpegErrorManager {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool corrupt;
};

void jpeg_on_error(j_common_ptr cinfo) {
  auto* manager = reinterpret_cast<JpegErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, manager->message);
  std::longjmp(manager->jump, 1);
}

// Warnings (level -1) mean damaged data: libjpeg-turbo would fill the rest with grey and
// carry on. Harmless ones are ignored; the others turn into errors. Nothing is printed.
void jpeg_on_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;
  const int code = cinfo->err->msg_code;
  if (code == JWRN_EXTRANEOUS_DATA || code == JWRN_JFIF_MAJOR || code == JWRN_ADOBE_XFORM ||
      code == JWRN_BOGUS_ICC) {
    return;
  }
  auto* manager = reinterpret_cast<JpegErrorManager*>(cinfo->err);
  if (!manager->corrupt) (*cinfo->err->format_message)(cinfo, manager->message);
  manager->corrupt = true;
}

// Called between the input passes libjpeg makes; stops a file with too many scans.
struct JpegScanLimit {
  jpeg_progress_mgr pub;
  int max_scans;
};

void jpeg_on_progress(j_common_ptr cinfo) {
  const auto* limit = reinterpret_cast<const JpegScanLimit*>(cinfo->progress);
  const auto* decompress = reinterpret_cast<j_decompress_ptr>(cinfo);
  if (decompress->input_scan_number > limit->max_scans) {
    auto* manager = reinterpret_cast<JpegErrorManager*>(cinfo->err);
    std::snprintf(manager->message, sizeof(manager->message), "more than %d progressive scans", limit->max_scans);
    std::longjmp(manager->jump, 1);
  }
}

struct JpegDecodeContext {
  jpeg_decompress_struct cinfo{};
  JpegErrorManager error{};
  JpegScanLimit scan_limit{};
  cv::Mat image;
  bool created = false;
  ~JpegDecodeContext() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

cv::Mat decode_jpeg(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  auto context = std::make_unique<JpegDecodeContext>();
  JpegDecodeContext* c = context.get();
  c->cinfo.err = jpeg_std_error(&c->error.pub);
  c->error.pub.error_exit = jpeg_on_error;
  c->error.pub.emit_message = jpeg_on_message;
  if (setjmp(c->error.jump)) {
    fail("{}: corrupt JPEG ({})", name, c->error.message);
  }
  jpeg_create_decompress(&c->cinfo);
  c->created = true;
  if (options.max_jpeg_scans > 0) {
    c->scan_limit.pub.progress_monitor = jpeg_on_progress;
    c->scan_limit.max_scans = options.max_jpeg_scans;
    c->cinfo.progress = &c->scan_limit.pub;
  }
  jpeg_mem_src(&c->cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&c->cinfo, TRUE);
  check_pixel_count(c->cinfo.image_width, c->cinfo.image_height, options, name, "JPEG");
  const J_COLOR_SPACE source = c->cinfo.jpeg_color_space;
  if (source == JCS_CMYK || source == JCS_YCCK) {
    fail("{}: CMYK JPEG images are not supported (convert to RGB first)", name);
  }
  const bool grey = source == JCS_GRAYSCALE;
  c->cinfo.out_color_space = grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(&c->cinfo);
  c->image.create(static_cast<int>(c->cinfo.output_height), static_cast<int>(c->cinfo.output_width),
                  grey ? CV_8UC1 : CV_8UC3);
  while (c->cinfo.output_scanline < c->cinfo.output_height && !c->error.corrupt) {
    JSAMPROW row = c->image.ptr<unsigned char>(static_cast<int>(c->cinfo.output_scanline));
    jpeg_read_scanlines(&c->cinfo, &row, 1);
  }
  if (!c->error.corrupt) jpeg_finish_decompress(&c->cinfo);
  if (c->error.corrupt) fail("{}: truncated or corrupt JPEG ({})", name, c->error.message);
  return std::move(c->image);
}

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

// ---------------------------------------------------------------- other formats (OpenCV)

cv::Mat decode_with_opencv(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                       const_cast<char*>(bytes.data()));
  cv::Mat image;
  try {
    image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    fail("{}: cannot decode image ({})", name, e.err);
  }
  if (image.empty()) fail("{}: not an image in a format Obscura reads (or a corrupt one)", name);
  check_pixel_count(image.cols, image.rows, options, name, "image");
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.channels() == 2 || image.channels() > 4) {
    fail("{}: unsupported channel count {}", name, image.channels());
  }
  const bool keep = options.keep_16bit && image.depth() == CV_16U && image.channels() == 1;
  if (image.depth() != CV_8U && !keep) {
    if (image.depth() == CV_16U) {
      image.convertTo(image, CV_8U, 1.0 / 257.0);
    } else if (image.depth() == CV_8S) {
      fail("{}: signed 8-bit images are not supported", name);
    } else {
      fail("{}: {}-bit samples are not supported here (expected 8 or 16-bit)", name,
           image.elemSize1() * 8);
    }
  }
  return image;
}

}  // namespace

ImageFormat parse_image_format(std::string_view name) {
  if (name == "jpg" || name == "jpeg") return ImageFormat::jpg;
  if (name == "png") return ImageFormat::png;
  if (name == "bilevel-png") return ImageFormat::bilevel_png;
  if (name == "pbm-zst") return ImageFormat::pbm_zst;
  fail("image format '{}': expected jpg, png, bilevel-png or pbm-zst", name);
}

std::string_view image_format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::jpg: return "jpg";
    case ImageFormat::png: return "png";
    case ImageFormat::bilevel_png: return "bilevel-png";
    case ImageFormat::pbm_zst: return "pbm-zst";
  }
  return "";
}

std::string_view image_format_extension(ImageFormat format) {
  switch (format) {
    case ImageFormat::jpg: return ".jpg";
    case ImageFormat::png:
    case ImageFormat::bilevel_png: return ".png";
    case ImageFormat::pbm_zst: return ".pbm.zst";
  }
  return "";
}

void EncodeOptions::check() const {
  if (jpeg_quality < 1 || jpeg_quality > 100) fail("jpeg quality {}: expected 1..100", jpeg_quality);
  if (png_compression < 0 || png_compression > 9) fail("png compression {}: expected 0..9", png_compression);
  if (bilevel_compression < 0 || bilevel_compression > 9) {
    fail("bilevel png compression {}: expected 0..9", bilevel_compression);
  }
  if (zstd_level < 1 || zstd_level > ZSTD_maxCLevel()) {
    fail("zstd level {}: expected 1..{}", zstd_level, ZSTD_maxCLevel());
  }
}

void DecodeOptions::check() const {
  if (max_pixels == 0) fail("max_pixels must be positive");
  if (max_jpeg_scans < 0) fail("max_jpeg_scans {}: expected 0 (no limit) or more", max_jpeg_scans);
}

bool is_two_valued(const cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC1) return false;
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* row = image.ptr<unsigned char>(y);
    for (int x = 0; x < image.cols; ++x) {
      if (row[x] != 0 && row[x] != 255) return false;
    }
  }
  return true;
}

std::string encode_image(const cv::Mat& image, ImageFormat format, const EncodeOptions& options) {
  options.check();
  if (image.empty()) fail("cannot encode an empty image");
  const bool bilevel = format == ImageFormat::bilevel_png || format == ImageFormat::pbm_zst;
  if (bilevel && !is_two_valued(image)) {
    fail("format {} needs a two-valued image (one channel, every pixel 0 or 255); this "
         "method's output has other values: use jpg or png",
         image_format_name(format));
  }
  const int type = image.type();
  if (type != CV_8UC1 && type != CV_8UC3 && !(format == ImageFormat::png && type == CV_16UC1)) {
    fail("cannot encode image of OpenCV type {} as {} (expected 8-bit grey or BGR{})", type,
         image_format_name(format), format == ImageFormat::png ? ", or 16-bit grey" : "");
  }
  switch (format) {
    case ImageFormat::jpg: {
      std::vector<unsigned char> buffer;
      if (!cv::imencode(".jpg", image, buffer, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
        fail("JPEG encoding failed");
      }
      return std::string(buffer.begin(), buffer.end());
    }
    case ImageFormat::png: return encode_png(image, false, options.png_compression);
    case ImageFormat::bilevel_png: return encode_png(image, true, options.bilevel_compression);
    case ImageFormat::pbm_zst: return encode_pbm_zst(image, options.zstd_level);
  }
  fail("unknown image format");
}

bool has_jpeg_signature(std::string_view bytes) { return is_jpeg(bytes); }

bool has_image_signature(std::string_view bytes) {
  return is_jpeg(bytes) || is_png(bytes) || is_zstd(bytes) || is_pbm(bytes);
}

cv::Mat decode_image(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  options.check();
  if (bytes.empty()) fail("{}: empty file (zero bytes)", name);
  if (is_jpeg(bytes)) return decode_jpeg(bytes, options, name);
  if (is_png(bytes)) return decode_png(bytes, options, name);
  if (is_zstd(bytes)) return decode_pbm_zst(bytes, options, name);
  if (is_pbm(bytes)) return decode_pbm(bytes, options, name);
  if (!options.allow_other_formats) {
    fail("{}: not a JPEG, PNG, PBM or PBM+zstd image", name);
  }
  return decode_with_opencv(bytes, options, name);
}

cv::Mat read_image(const std::filesystem::path& path, const DecodeOptions& options) {
  if (std::filesystem::is_directory(path)) fail("{}: is a folder, not an image", path.string());
  const std::string bytes = read_file(path);
  return decode_image(bytes, options, path.string());
}

void write_image(const std::filesystem::path& path, const cv::Mat& image, ImageFormat format,
                 const EncodeOptions& options) {
  write_file_atomic(path, encode_image(image, format, options));
}

}  // namespace obscura
