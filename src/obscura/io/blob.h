#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace obscura {

// A checksummed, versioned envelope for cached binary data (features, descriptors):
//   "OBSC" | kind (8 bytes, e.g. "FEATURES") | format version (u32) |
//   payload size (u64) | SHA-256 of the payload (32 bytes) | payload
// Integers are little-endian. Opening checks every field, so a truncated, corrupted or
// foreign blob gives an error naming `context` instead of garbage.
std::string seal_blob(std::string_view kind, uint32_t version, std::string_view payload);
// The payload of `blob`; throws naming `context` when it is not a `kind` blob of
// `version` (the message ending in `remedy`) or fails its checksum.
std::string_view open_blob(std::string_view blob, std::string_view kind, uint32_t version,
                           std::string_view context, std::string_view remedy = "recompute the cache");

// Appends little-endian values to a byte string.
class ByteWriter {
 public:
  void u8(uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void u32(uint32_t v) { raw(&v, sizeof v); }
  void u64(uint64_t v) { raw(&v, sizeof v); }
  void i32(int32_t v) { raw(&v, sizeof v); }
  void f32(float v) { raw(&v, sizeof v); }
  // Length (u32) then bytes.
  void string(std::string_view s);
  void raw(const void* data, size_t size) { bytes_.append(static_cast<const char*>(data), size); }

  const std::string& bytes() const { return bytes_; }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

// Reads what ByteWriter wrote; every read checks the remaining length and throws naming
// `context` and the byte offset when the data end early.
class ByteReader {
 public:
  ByteReader(std::string_view bytes, std::string_view context) : bytes_(bytes), context_(context) {}

  uint8_t u8();
  uint32_t u32();
  uint64_t u64();
  int32_t i32();
  float f32();
  std::string string();
  void raw(void* out, size_t size);

  size_t offset() const { return offset_; }
  size_t remaining() const { return bytes_.size() - offset_; }
  // Throws unless every byte was read (trailing bytes mean a different layout).
  void expect_end() const;
  [[noreturn]] void fail_here(std::string_view what) const;

 private:
  std::string_view bytes_;
  std::string context_;
  size_t offset_ = 0;
};

}  // namespace obscura
