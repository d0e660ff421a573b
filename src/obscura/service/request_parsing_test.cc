#include "obscura/service/request_parsing.h"

#include <gtest/gtest.h>

#include "obscura/service/service_error.h"

namespace obscura {
namespace {

const Camera kCamera(CameraModel::kPinhole, 768, 512, {690.0, 690.5, 384.0, 256.0});

RequestParts parts(const std::string& query_text) {
  RequestParts parts;
  parts["image"] = {"\x89PNG...", "image/png", "q.png"};
  parts["query"] = {query_text, "application/json", ""};
  return parts;
}

// The message of the bad_request the parts are refused with ("" when accepted).
std::string refusal(const RequestParts& parts, const RequestLimits& limits = {}) {
  try {
    parse_localize_request(parts, {}, limits);
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.type(), ServiceErrorType::kBadRequest) << e.what();
    return e.what();
  }
  return "";
}

TEST(RequestParsing, ClientJsonRoundTrips) {
  QueryOptions options;
  options.solver = "lt";
  options.top_k = 4;
  options.ransac_seed = 7;
  RequestParts request = parts(query_json("0004.jpg", kCamera, options).dump());
  const Eigen::VectorXf descriptor = Eigen::VectorXf::LinSpaced(32, -1.0f, 1.0f);
  request["global_descriptor"] = {encode_global_descriptor(descriptor), "application/octet-stream", ""};
  LocalizeOptions defaults;
  defaults.min_inliers = 20;
  const LocalizeRequest parsed = parse_localize_request(request, defaults, {});
  EXPECT_EQ(parsed.name, "0004.jpg");
  EXPECT_EQ(parsed.camera, kCamera);
  EXPECT_EQ(parsed.options.solver, PoseSolver::kLocalTriangulation);
  EXPECT_EQ(parsed.options.top_k, 4);
  EXPECT_EQ(parsed.options.ransac.seed, 7u);
  EXPECT_EQ(parsed.options.min_inliers, 20);  // the server's setting
  EXPECT_EQ(parsed.image, "\x89PNG...");
  ASSERT_TRUE(parsed.global_descriptor.has_value());
  EXPECT_EQ(*parsed.global_descriptor, descriptor);  // bit-exact
}

TEST(RequestParsing, CameraAsColmapText) {
  const LocalizeRequest parsed =
      parse_localize_request(parts(R"({"camera": "SIMPLE_RADIAL 640 480 500 320 240 0.01"})"), {}, {});
  EXPECT_EQ(parsed.camera.model, CameraModel::kSimpleRadial);
  EXPECT_EQ(parsed.name, "query");
}

// Issue 18, defect 7: numbers beyond their type were a 500 (1e400), wrapped (width
// 2^32 + 1536 read as 1536 and localized) or misreported (top_k 2^40 as "got 0").
TEST(RequestParsing, IntegersOutOfRangeAreRefusedWithTheValueSent) {
  const std::string params = R"("params": [690, 384, 256])";
  auto camera_with_width = [&](const std::string& width) {
    return parts(R"({"camera": {"model": "SIMPLE_PINHOLE", "width": )" + width + R"(, "height": 512, )" + params + "}}");
  };
  EXPECT_NE(refusal(camera_with_width("1e400")).find("query"), std::string::npos);
  const std::string wrapped = refusal(camera_with_width("4294968832"));
  EXPECT_NE(wrapped.find("query.camera.width"), std::string::npos) << wrapped;
  EXPECT_NE(wrapped.find("4294968832"), std::string::npos) << wrapped;
  EXPECT_NE(refusal(camera_with_width("-768")).find("query.camera.width"), std::string::npos);
  EXPECT_NE(refusal(camera_with_width("768.5")).find("query.camera.width"), std::string::npos);
  const std::string camera = query_json("q", kCamera, {})["camera"].dump();
  const std::string huge_top_k = refusal(parts(R"({"camera": )" + camera + R"(, "options": {"top_k": 1099511627776}})"));
  EXPECT_NE(huge_top_k.find("1099511627776"), std::string::npos) << huge_top_k;
  const std::string huge_inliers =
      refusal(parts(R"({"camera": )" + camera + R"(, "options": {"min_inliers": 18446744073709551615}})"));
  EXPECT_NE(huge_inliers.find("query.options.min_inliers"), std::string::npos) << huge_inliers;
}

TEST(RequestParsing, MalformedRequestsNameTheField) {
  EXPECT_NE(refusal(parts("{\"camera\": ")).find("malformed JSON"), std::string::npos);
  EXPECT_NE(refusal(parts("[1, 2]")).find("expected a JSON object"), std::string::npos);
  EXPECT_NE(refusal(parts("{}")).find("missing \"camera\""), std::string::npos);
  EXPECT_NE(refusal(parts(R"({"camera": "PINHOLE 768 512 690"})")).find("query.camera"), std::string::npos);
  EXPECT_NE(refusal(parts(R"({"camera": {"model": "FISHEYE", "width": 1, "height": 1, "params": []}})"))
                .find("query.camera"),
            std::string::npos);
  const std::string camera = query_json("q", kCamera, {})["camera"].dump();
  EXPECT_NE(refusal(parts(R"({"camera": )" + camera + R"(, "extra": 1})")).find("unknown key \"extra\""),
            std::string::npos);
  EXPECT_NE(refusal(parts(R"({"camera": )" + camera + R"(, "options": {"top_k": 0}})")).find("query.options.top_k: expected >= 1"),
            std::string::npos);
  EXPECT_NE(refusal(parts(R"({"camera": )" + camera + R"(, "options": {"top_k": 500}})")).find("limit of 50"),
            std::string::npos);
  // The field the client sent, not the server's command-line flag.
  EXPECT_EQ(refusal(parts(R"({"camera": )" + camera + R"(, "options": {"solver": "p4p"}})")),
            "query.options.solver: expected e5p1, lt or e5p1+lt, got 'p4p'");
  EXPECT_NE(refusal(parts(R"({"camera": )" + camera + R"(, "options": {"max_error": 3}})"))
                .find("unknown option \"max_error\""),
            std::string::npos);

  RequestParts no_image = parts(R"({"camera": )" + camera + "}");
  no_image.erase("image");
  EXPECT_NE(refusal(no_image).find("missing form field \"image\""), std::string::npos);
  RequestParts odd_descriptor = parts(R"({"camera": )" + camera + "}");
  odd_descriptor["global_descriptor"] = {"abcde", "application/octet-stream", ""};
  EXPECT_NE(refusal(odd_descriptor).find("multiple of 4"), std::string::npos);
  RequestParts nan_descriptor = parts(R"({"camera": )" + camera + "}");
  Eigen::VectorXf nan(2);
  nan << 1.0f, std::nanf("");
  nan_descriptor["global_descriptor"] = {encode_global_descriptor(nan), "application/octet-stream", ""};
  EXPECT_NE(refusal(nan_descriptor).find("not finite"), std::string::npos);
  RequestParts extra_field = parts(R"({"camera": )" + camera + "}");
  extra_field["photo"] = {"x", "", ""};
  EXPECT_NE(refusal(extra_field).find("unknown form field \"photo\""), std::string::npos);
}

}  // namespace
}  // namespace obscura
