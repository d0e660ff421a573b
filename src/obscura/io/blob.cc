#include "obscura/io/blob.h"

#include <array>
#include <bit>

#include "obscura/util/error.h"
#include "obscura/util/sha256.h"

namespace obscura {
namespace {

static_assert(std::endian::native == std::endian::little,
              "blobs are written with the host's byte order, which must be little-endian");

constexpr std::string_view kMagic = "OBSC";
constexpr size_t kKindSize = 8;
constexpr size_t kHeaderSize = 4 + kKindSize + 4 + 8 + 32;

std::string padded_kind(std::string_view kind) {
  if (kind.empty() || kind.size() > kKindSize) fail("blob kind '{}' must have 1..8 characters", kind);
  std::string result(kind);
  result.resize(kKindSize, ' ');
  return result;
}

std::string printable(std::string_view bytes) {
  std::string result;
  for (char c : bytes) result += (c >= 32 && c < 127) ? c : '?';
  while (!result.empty() && result.back() == ' ') result.pop_back();
  return result;
}

}  // namespace

std::string seal_blob(std::string_view kind, uint32_t version, std::string_view payload) {
  ByteWriter writer;
  writer.raw(kMagic.data(), kMagic.size());
  const std::string k = padded_kind(kind);
  writer.raw(k.data(), k.size());
  writer.u32(version);
  writer.u64(payload.size());
  Sha256 hash;
  hash.update(payload);
  const std::array<uint8_t, 32> digest = hash.finish();
  writer.raw(digest.data(), digest.size());
  writer.raw(payload.data(), payload.size());
  return writer.take();
}

std::string_view open_blob(std::string_view blob, std::string_view kind, uint32_t version,
                           std::string_view context, std::string_view remedy) {
  if (blob.size() < kHeaderSize || blob.substr(0, 4) != kMagic) {
    fail("{}: not an Obscura data blob (missing the OBSC header; {} bytes)", context, blob.size());
  }
  const std::string expected_kind = padded_kind(kind);
  if (blob.substr(4, kKindSize) != expected_kind) {
    fail("{}: holds '{}' data, expected '{}'", context, printable(blob.substr(4, kKindSize)), kind);
  }
  ByteReader header(blob.substr(4 + kKindSize, 12), context);
  const uint32_t found_version = header.u32();
  const uint64_t size = header.u64();
  if (found_version != version) {
    fail("{}: {} format version {}, this build reads version {} ({})", context, kind, found_version, version,
         remedy);
  }
  if (size != blob.size() - kHeaderSize) {
    fail("{}: header announces {} payload bytes but {} follow (truncated or padded)", context,
         size, blob.size() - kHeaderSize);
  }
  const std::string_view payload = blob.substr(kHeaderSize);
  Sha256 hash;
  hash.update(payload);
  const std::array<uint8_t, 32> digest = hash.finish();
  if (std::memcmp(digest.data(), blob.data() + kHeaderSize - 32, 32) != 0) {
    fail("{}: checksum mismatch, the {} data are corrupted", context, kind);
  }
  return payload;
}

void ByteWriter::string(std::string_view s) {
  u32(static_cast<uint32_t>(s.size()));
  raw(s.data(), s.size());
}

void ByteReader::raw(void* out, size_t size) {
  if (size > remaining()) {
    fail_here(fmt::format("expected {} more bytes, {} left", size, remaining()));
  }
  std::memcpy(out, bytes_.data() + offset_, size);
  offset_ += size;
}

uint8_t ByteReader::u8() { uint8_t v; raw(&v, sizeof v); return v; }
uint32_t ByteReader::u32() { uint32_t v; raw(&v, sizeof v); return v; }
uint64_t ByteReader::u64() { uint64_t v; raw(&v, sizeof v); return v; }
int32_t ByteReader::i32() { int32_t v; raw(&v, sizeof v); return v; }
float ByteReader::f32() { float v; raw(&v, sizeof v); return v; }

std::string ByteReader::string() {
  const uint32_t size = u32();
  if (size > remaining()) fail_here(fmt::format("string of {} bytes, {} left", size, remaining()));
  std::string s(bytes_.substr(offset_, size));
  offset_ += size;
  return s;
}

void ByteReader::expect_end() const {
  if (remaining() != 0) fail_here(fmt::format("{} unexpected trailing bytes", remaining()));
}

void ByteReader::fail_here(std::string_view what) const {
  fail("{}: malformed at byte {}: {}", context_, offset_, what);
}

}  // namespace obscura
