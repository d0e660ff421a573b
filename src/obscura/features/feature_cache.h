#pragma once

#include <string>
#include <string_view>

#include "obscura/features/features.h"

namespace obscura {

// How float descriptors are stored: half precision halves their bytes but rounds them
// (about 3 significant digits), which can change a near-tie neighbour.
enum class FloatStorage { kFloat32, kFloat16 };

// Features as a self-checking binary blob (obscura/io/blob.h, kind "FEATURES", format 2),
// so the map stores the features of its images once and localization extracts only the
// query. `signature` is the extractor's signature (FeatureExtractor::signature()). Byte
// (SIFT) and binary descriptors are stored as they are, float ones per `float_storage`.
std::string serialize_features(const Features& features, std::string_view signature,
                               FloatStorage float_storage = FloatStorage::kFloat32);

// The features in `blob`. Throws naming `context` when the blob is truncated, corrupted,
// of another format version (format 1, float32 SIFT, included: rebuild the map), or (with a non-empty `expected_signature`) was made by an
// extractor with other settings.
Features deserialize_features(std::string_view blob, std::string_view context,
                              std::string_view expected_signature = "");

// The extractor signature stored in `blob` (after the same integrity checks).
std::string features_signature(std::string_view blob, std::string_view context);

}  // namespace obscura
