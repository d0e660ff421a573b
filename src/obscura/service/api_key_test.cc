#include "obscura/service/api_key.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(ApiKey, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(constant_time_equals("s3cret-key-0123456", "s3cret-key-0123456"));
  EXPECT_FALSE(constant_time_equals("s3cret-key-0123456", "s3cret-key-0123457"));
  EXPECT_FALSE(constant_time_equals("s3cret-key-0123456", "s3cret-key-012345"));  // a prefix
  EXPECT_FALSE(constant_time_equals("s3cret-key-0123456", ""));
  EXPECT_TRUE(constant_time_equals("", ""));
}

TEST(ApiKey, KeyFileIsTrimmedAndValidated) {
  const auto dir = testing::temp_dir("api_key");
  write_file_atomic(dir / "key", "  0123456789abcdef-key \r\nsecond line\n");
  EXPECT_EQ(read_api_key_file(dir / "key"), "0123456789abcdef-key");
  write_file_atomic(dir / "empty", "\n\n");
  EXPECT_THROW(read_api_key_file(dir / "empty"), Error);
  write_file_atomic(dir / "short", "abc\n");
  EXPECT_THROW(read_api_key_file(dir / "short"), Error);
  try {
    read_api_key_file(dir / "absent");
    ADD_FAILURE() << "a missing key file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent: no such file"), std::string::npos) << e.what();
  }
}

TEST(ApiKey, PresentedKeyComesFromBearerOrXApiKey) {
  EXPECT_EQ(presented_api_key("Bearer abc", ""), "abc");
  EXPECT_EQ(presented_api_key("", "xyz"), "xyz");
  EXPECT_EQ(presented_api_key("Bearer abc", "xyz"), "abc");
  EXPECT_FALSE(presented_api_key("Basic dXNlcg==", "").has_value());
  EXPECT_FALSE(presented_api_key("", "").has_value());
}

}  // namespace
}  // namespace obscura
