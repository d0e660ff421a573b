#include "obscura/features/feature_cache.h"

#include "obscura/io/blob.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr std::string_view kKind = "FEATURES";
// Version 2 states the descriptor kind and stores SIFT as bytes (version 1 held SIFT as
// float32 and guessed binary from the element size); version 1 blobs are refused.
constexpr uint32_t kVersion = 2;
constexpr std::string_view kRemedy =
    "features from before byte descriptors: rebuild the map with `obscura map build`, or recompute the cache";

// How the descriptor rows are stored.
enum Storage : uint8_t {
  kNoDescriptors = 0,
  kFloat32 = 1,      // DescriptorKind::kFloat
  kFloat16 = 2,      // DescriptorKind::kFloat, rounded to half precision
  kUint8 = 3,        // DescriptorKind::kUint8
  kBinaryBytes = 4,  // DescriptorKind::kBinary
};

size_t element_size(uint8_t storage) { return storage == kFloat32 ? 4 : storage == kFloat16 ? 2 : 1; }

Features read_payload(ByteReader& reader, std::string& signature) {
  Features features;
  signature = reader.string();
  features.extractor = reader.string();
  const int32_t width = reader.i32();
  const int32_t height = reader.i32();
  if (width < 0 || height < 0) reader.fail_here("negative image size");
  features.image_size = cv::Size(width, height);
  const uint32_t count = reader.u32();
  if (static_cast<uint64_t>(count) * 20 > reader.remaining()) {
    reader.fail_here(fmt::format("{} keypoints do not fit in the remaining bytes", count));
  }
  features.keypoints.resize(count);
  for (Keypoint& kp : features.keypoints) {
    kp.x = reader.f32();
    kp.y = reader.f32();
    kp.scale = reader.f32();
    kp.orientation = reader.f32();
    kp.score = reader.f32();
  }
  const uint8_t storage = reader.u8();
  const uint32_t cols = reader.u32();
  if (storage > kBinaryBytes) reader.fail_here(fmt::format("unknown descriptor storage {}", storage));
  if (storage != kNoDescriptors) {
    const size_t element = element_size(storage);
    if (cols == 0 || static_cast<uint64_t>(count) * cols * element != reader.remaining()) {
      reader.fail_here(fmt::format("{} descriptors of {} values do not match the {} bytes left", count, cols,
                                   reader.remaining()));
    }
    features.descriptor_kind = storage == kUint8 ? DescriptorKind::kUint8
                               : storage == kBinaryBytes ? DescriptorKind::kBinary : DescriptorKind::kFloat;
    const int rows = static_cast<int>(count);
    if (storage == kFloat16) {
      cv::Mat half(rows, static_cast<int>(cols), CV_16F);
      if (count > 0) reader.raw(half.data, half.total() * element);
      half.convertTo(features.descriptors, CV_32F);
    } else {
      features.descriptors.create(rows, static_cast<int>(cols), descriptor_cv_type(features.descriptor_kind));
      if (count > 0) reader.raw(features.descriptors.data, static_cast<size_t>(count) * cols * element);
    }
  }
  reader.expect_end();
  return features;
}

}  // namespace

std::string serialize_features(const Features& features, std::string_view signature, FloatStorage float_storage) {
  features.check("features to serialize");
  ByteWriter writer;
  writer.string(signature);
  writer.string(features.extractor);
  writer.i32(features.image_size.width);
  writer.i32(features.image_size.height);
  writer.u32(static_cast<uint32_t>(features.keypoints.size()));
  for (const Keypoint& kp : features.keypoints) {
    writer.f32(kp.x);
    writer.f32(kp.y);
    writer.f32(kp.scale);
    writer.f32(kp.orientation);
    writer.f32(kp.score);
  }
  if (features.descriptors.cols == 0) {
    writer.u8(kNoDescriptors);
    writer.u32(0);
  } else {
    cv::Mat d = features.descriptors.isContinuous() ? features.descriptors : features.descriptors.clone();
    uint8_t storage = kUint8;
    switch (features.descriptor_kind) {
      case DescriptorKind::kFloat:
        storage = float_storage == FloatStorage::kFloat16 ? kFloat16 : kFloat32;
        if (storage == kFloat16) {
          if (!cv::checkRange(d, true, nullptr, -65504, 65504)) {
            fail("features to serialize: a float descriptor value exceeds half precision's range (store as float32)");
          }
          d.convertTo(d, CV_16F);
        }
        break;
      case DescriptorKind::kUint8: storage = kUint8; break;
      case DescriptorKind::kBinary: storage = kBinaryBytes; break;
    }
    writer.u8(storage);
    writer.u32(static_cast<uint32_t>(d.cols));
    if (d.rows > 0) writer.raw(d.data, d.total() * d.elemSize());
  }
  return seal_blob(kKind, kVersion, writer.bytes());
}

Features deserialize_features(std::string_view blob, std::string_view context,
                              std::string_view expected_signature) {
  ByteReader reader(open_blob(blob, kKind, kVersion, context, kRemedy), context);
  std::string signature;
  Features features = read_payload(reader, signature);
  if (!expected_signature.empty() && signature != expected_signature) {
    fail("{}: features were computed by '{}', expected '{}' (recompute them)", context,
         signature, expected_signature);
  }
  features.check(std::string(context));
  return features;
}

std::string features_signature(std::string_view blob, std::string_view context) {
  ByteReader reader(open_blob(blob, kKind, kVersion, context, kRemedy), context);
  std::string signature;
  read_payload(reader, signature);
  return signature;
}

}  // namespace obscura
