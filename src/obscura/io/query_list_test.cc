#include "obscura/io/query_list.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

fs::path write_list(const std::string& name, const std::string& text) {
  const fs::path file = testing::temp_dir("query_list") / name;
  write_file_atomic(file, text);
  return file;
}

TEST(QueryListTest, ReadsNamesAsGivenWithTheirIntrinsicsSkippingCommentsAndBlankLines) {
  const fs::path file = write_list("ok.txt",
                                   "# hloc queries_with_intrinsics.txt\n"
                                   "\n"
                                   "night/IMG_0001.jpg SIMPLE_RADIAL 1600 1200 1469.2 800 600 -0.0353\n"
                                   "day/b.png PINHOLE 640 480 500 501 320 240\r\n");
  const std::vector<ListedQuery> queries = read_query_list_with_intrinsics(file);
  ASSERT_EQ(queries.size(), 2u);
  EXPECT_EQ(queries[0].name, "night/IMG_0001.jpg");
  EXPECT_EQ(queries[0].line, 3);
  EXPECT_EQ(queries[0].camera, Camera(CameraModel::kSimpleRadial, 1600, 1200, {1469.2, 800, 600, -0.0353}));
  EXPECT_EQ(queries[1].name, "day/b.png");
  EXPECT_EQ(queries[1].line, 4);
  EXPECT_EQ(queries[1].camera, Camera(CameraModel::kPinhole, 640, 480, {500, 501, 320, 240}));
}

TEST(QueryListTest, AMalformedLineIsAnErrorNamingTheFileAndLine) {
  const std::string good = "a.jpg PINHOLE 640 480 500 500 320 240\n";
  struct Case {
    std::string text, expected;
  };
  for (const Case& c : std::vector<Case>{
           {good + "b.jpg\n", ":2: expected 'name MODEL WIDTH HEIGHT PARAMS...', found only the name 'b.jpg'"},
           {good + "# c\nb.jpg PINHOLE 640 480 500 500 320\n", ":3: query b.jpg: camera PINHOLE: expected 4 parameters"},
           {good + "b.jpg FISHEYE9 640 480 1 2 3\n", ":2: query b.jpg: unknown camera model 'FISHEYE9'"},
           {good + "b.jpg PINHOLE 640 480 500 500 320 x\n", ":2: query b.jpg: camera 'PINHOLE 640 480 500 500 320 x'"},
           {good + good, ":2: query a.jpg is already listed on line 1"},
           {"# nothing\n\n", ": lists no queries"},
       }) {
    const fs::path file = write_list("bad.txt", c.text);
    const std::string error = testing::error_of([&] { read_query_list_with_intrinsics(file); });
    EXPECT_NE(error.find(file.string() + c.expected), std::string::npos) << error;
  }
  EXPECT_NE(testing::error_of([] { read_query_list_with_intrinsics("/nonexistent/list.txt"); }).find("cannot open"),
            std::string::npos);
}

}  // namespace
}  // namespace obscura
