#include "obscura/io/label_map_codec.h"

#include <cstring>
#include <memory>

#include <zstd.h>

#include "obscura/util/error.h"
#include "obscura/util/sha256.h"

namespace obscura {
namespace {

// Version 02: magic, width and height (int32), one zstd frame carrying zstd's own
// content checksum. Version 01 (still read) held the first 8 hex digits of the frame's
// SHA-256 between the size and the frame.
constexpr char kMagic[8] = {'O', 'B', 'S', 'L', 'B', 'L', '0', '2'};
constexpr char kMagicVersion1[8] = {'O', 'B', 'S', 'L', 'B', 'L', '0', '1'};
constexpr size_t kSizeBytes = 2 * sizeof(int32_t);
constexpr size_t kVersion1ChecksumBytes = 8;

// The zstd frame header's descriptor byte follows the 4-byte magic number; bit 2 is the
// Content_Checksum_flag (RFC 8878, 3.1.1.1.1).
bool has_content_checksum(std::string_view frame) { return frame.size() > 4 && (frame[4] & 0x04) != 0; }

}  // namespace

std::string encode_label_map(const cv::Mat& labels) {
  if (labels.type() != CV_32S) fail("label map must be CV_32S");
  const cv::Mat contiguous = labels.isContinuous() ? labels : labels.clone();
  const size_t raw_size = contiguous.total() * sizeof(int32_t);
  std::string compressed(ZSTD_compressBound(raw_size), '\0');
  const std::unique_ptr<ZSTD_CCtx, size_t (*)(ZSTD_CCtx*)> context(ZSTD_createCCtx(), ZSTD_freeCCtx);
  if (!context) fail("cannot compress label map: out of memory");
  ZSTD_CCtx_setParameter(context.get(), ZSTD_c_compressionLevel, 3);
  ZSTD_CCtx_setParameter(context.get(), ZSTD_c_checksumFlag, 1);
  const size_t written = ZSTD_compress2(context.get(), compressed.data(), compressed.size(), contiguous.data, raw_size);
  if (ZSTD_isError(written)) fail("cannot compress label map: {}", ZSTD_getErrorName(written));
  compressed.resize(written);

  std::string blob(kMagic, sizeof(kMagic));
  const int32_t size[2] = {contiguous.cols, contiguous.rows};
  blob.append(reinterpret_cast<const char*>(size), sizeof(size));
  blob += compressed;
  return blob;
}

cv::Mat decode_label_map(std::string_view blob, std::string_view context, size_t max_pixels) {
  const bool version1 = blob.size() >= sizeof(kMagic) && std::memcmp(blob.data(), kMagicVersion1, sizeof(kMagic)) == 0;
  const size_t header_size = sizeof(kMagic) + kSizeBytes + (version1 ? kVersion1ChecksumBytes : 0);
  if (blob.size() < header_size || (!version1 && std::memcmp(blob.data(), kMagic, sizeof(kMagic)) != 0)) {
    fail("{}: not a label map blob", context);
  }
  int32_t size[2];
  std::memcpy(size, blob.data() + sizeof(kMagic), sizeof(size));
  const std::string_view compressed = blob.substr(header_size);
  if (version1) {
    const std::string_view checksum = blob.substr(sizeof(kMagic) + kSizeBytes, kVersion1ChecksumBytes);
    if (sha256_hex(compressed).substr(0, kVersion1ChecksumBytes) != checksum) {
      fail("{}: label map blob is corrupt (checksum)", context);
    }
  } else if (!has_content_checksum(compressed)) {
    fail("{}: label map blob is corrupt (no zstd content checksum)", context);
  }
  if (size[0] <= 0 || size[1] <= 0 || static_cast<size_t>(size[0]) * static_cast<size_t>(size[1]) > max_pixels) {
    fail("{}: label map claims an invalid size {}x{}", context, size[0], size[1]);
  }
  cv::Mat labels(size[1], size[0], CV_32S);
  const size_t raw_size = labels.total() * sizeof(int32_t);
  const size_t read = ZSTD_decompress(labels.data, raw_size, compressed.data(), compressed.size());
  if (ZSTD_isError(read)) fail("{}: label map blob is corrupt ({})", context, ZSTD_getErrorName(read));
  if (read != raw_size) fail("{}: label map blob does not decompress to its size", context);
  return labels;
}

}  // namespace obscura
