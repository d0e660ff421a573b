// JPEG decoding (libjpeg-turbo) with the pixel and scan limits of DecodeOptions.

#include <csetjmp>
#include <cstdio>
#include <memory>

#include <jpeglib.h>
#include <jerror.h>

#include "obscura/io/image_format_codecs.h"
#include "obscura/util/error.h"

// libjpeg and libpng report errors by longjmp. Every function below that calls setjmp
// keeps its C++ state in a heap context created before setjmp and declares no object
// with a destructor after it, so the jump never skips a destructor.

namespace obscura::codec_detail {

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

}  // namespace obscura::codec_detail
