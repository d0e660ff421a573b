// The service end to end on a small fountain-P11 map: a server on a free loopback port,
// the client library against it, every documented refusal, overload, https. The limits
// on hostile requests are in server_limits_test.cc; the CLI against the server (client,
// serve, SIGTERM) is in apps/obscura/cmd_serve_test.cc.

#include "obscura/service/server_test_fixture.h"

namespace obscura {
namespace {

TEST_F(ServerTest, MapEndpointTellsTheSchemeWithoutServerPaths) {
  ServiceClient c = client();
  const MapInfo info = c.map_info();
  EXPECT_EQ(info.scheme.method, "canny");
  EXPECT_EQ(info.query_form, "two-valued");
  EXPECT_EQ(info.references, 5);
  EXPECT_TRUE(info.client_computes_descriptor);
  const ServiceReply reply = c.get("/v1/map");
  EXPECT_EQ(reply.body.dump().find(map_.parent_path().string()), std::string::npos) << reply.body.dump();
  EXPECT_EQ(c.get("/healthz").status, 200);
  EXPECT_EQ(c.get("/v1/nothing").status, 404);
}

TEST_F(ServerTest, PosesEqualTheLibraryForTheSameInputsAndSeed) {
  const Localizer library(map_, {testing::shared_models_dir(), std::nullopt});
  ServiceClient c = client();
  int localized = 0;
  for (const std::string& name : scene().queries) {
    for (const PoseSolver solver : {PoseSolver::kE5p1, PoseSolver::kLocalTriangulation}) {
      QueryOptions remote;
      remote.solver = pose_solver_name(solver);
      remote.ransac_seed = 7;
      const ServiceReply reply = c.localize(encoded(name), name, scene().camera(name), remote);
      ASSERT_EQ(reply.status, 200) << reply.body.dump();

      QueryInput query;
      query.name = name;
      query.image = read_image(scene().image(name));
      query.camera = scene().camera(name);
      LocalizeOptions options;
      options.solver = solver;
      options.ransac.seed = 7;
      const nlohmann::json expected = localization_result_to_json(library.localize(query, options));
      ASSERT_EQ(reply.body["localized"], expected["localized"]) << name << " " << remote.solver.value();
      EXPECT_EQ(reply.body["inliers"], expected["inliers"]) << name;
      if (expected["localized"]) {
        EXPECT_TRUE(same_pose(reply.body["pose"], expected["pose"])) << name << reply.body["pose"].dump();
        // The answer carries the pose's covariance, as the library computes it.
        ASSERT_TRUE(reply.body.contains("uncertainty")) << reply.body.dump();
        EXPECT_NEAR(reply.body["uncertainty"]["position_sigma"].get<double>(),
                    expected["uncertainty"]["position_sigma"].get<double>(),
                    1e-9 * expected["uncertainty"]["position_sigma"].get<double>())
            << name;
        ++localized;
      }
    }
  }
  EXPECT_GE(localized, 4);  // at least 0005 and one end query with both solvers
}

TEST_F(ServerTest, MalformedRequestsGetTheirDocumentedStatusAndServingContinues) {
  const std::string name = "0005.jpg";
  const std::string boundary = "obscura-test-boundary";
  const std::string multipart = "multipart/form-data; boundary=" + boundary;
  const std::string camera_json = query_json(name, scene().camera(name), {}).dump();
  const EncodedQuery good = encoded(name);
  auto send = [&](const std::string& request) {
    RawConnection connection(port_);
    EXPECT_TRUE(connection.connected());
    connection.send(request);
    return connection.receive_all();
  };
  auto body_of = [&](const std::vector<Part>& parts) { return multipart_body(parts, boundary); };
  auto post = [&](const std::string& body, const std::string& key = kApiKey) {
    return send(post_request(body, multipart, body.size(), key));
  };

  const std::string photo = read_file(scene().image(name));  // the original photo, as PNG
  struct Case {
    std::string what, response;
    int status;
    std::string type;
  };
  const std::string valid = body_of({{"image", good.image, "image/png"}, {"query", camera_json, "application/json"}});
  const std::vector<Case> cases = {
      {"malformed JSON", post(body_of({{"image", good.image, "image/png"}, {"query", "{\"camera\": ", "application/json"}})),
       400, "bad_request"},
      {"truncated multipart", send(post_request(valid.substr(0, valid.size() / 2), multipart, valid.size() / 2)), 400,
       "bad_request"},
      {"a non-image", post(body_of({{"image", "hello, not an image", "image/png"}, {"query", camera_json, "application/json"}})),
       415, "unsupported_media_type"},
      {"a PNG claiming 20000x20000",
       post(body_of({{"image", png_claiming_20000_squared(), "image/png"}, {"query", camera_json, "application/json"}})),
       413, "payload_too_large"},
      {"a wrong API key", post(valid, "wrong-key-0123456789"), 401, "unauthorized"},
      {"a missing API key", post(valid, ""), 401, "unauthorized"},
      {"a photo sent to a borders map",
       post(body_of({{"image", photo, "image/png"}, {"query", camera_json, "application/json"}})), 422, "not_in_scheme"},
      {"not multipart", send(post_request(camera_json, "application/json", camera_json.size())), 415,
       "unsupported_media_type"},
      {"a camera of another size",
       post(body_of({{"image", good.image, "image/png"},
                     {"query", query_json(name, scene().camera(name).scaled(0.5), {}).dump(), "application/json"}})),
       400, "bad_request"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(status_of(c.response), c.status) << c.what << "\n" << c.response.substr(0, 400);
    const size_t body = c.response.find("\r\n\r\n");
    ASSERT_NE(body, std::string::npos) << c.what;
    const nlohmann::json json = nlohmann::json::parse(c.response.substr(body + 4), nullptr, false);
    ASSERT_TRUE(json.is_object()) << c.what << ": " << c.response.substr(body + 4);
    EXPECT_EQ(json["error"]["type"], c.type) << c.what;
    EXPECT_EQ(c.response.find(map_.parent_path().string()), std::string::npos) << c.what << " names a server path";
    if (c.status == 422) {
      EXPECT_NE(json["error"]["message"].get<std::string>().find("not in the map's scheme"), std::string::npos);
    }
  }

  // Still serving, and serving the same answer as before.
  const ServiceReply after = client().localize(good, name, scene().camera(name), {});
  ASSERT_EQ(after.status, 200);
  EXPECT_TRUE(after.body["localized"].get<bool>()) << after.body.dump();
  const std::string metrics = client().get("/metrics").body.get<std::string>();
  for (const std::string type : {"bad_request", "unsupported_media_type", "payload_too_large", "unauthorized",
                                 "not_in_scheme"}) {
    EXPECT_NE(metrics.find("obscura_errors_total{type=\"" + type + "\"}"), std::string::npos) << type << metrics;
  }
  EXPECT_NE(metrics.find("obscura_requests_total{endpoint=\"/v1/localize\",code=\"422\"}"), std::string::npos);
}

TEST_F(ServerTest, FullQueueAnswers503AndRecovers) {
  ServerOptions options;
  options.port = 0;
  options.threads = 1;
  options.queue_capacity = 0;
  options.limits.read_timeout_s = 2;
  LocalizationServer small(map_, {testing::shared_models_dir(), std::nullopt}, options);
  const int port = small.bind();
  std::thread serving([&] { small.serve(); });
  {
    // A client that sends half a request holds the only worker until the read timeout.
    RawConnection slow(port);
    slow.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n");
    std::this_thread::sleep_for(300ms);
    ServiceClient c("http://127.0.0.1:" + std::to_string(port), {});
    const ServiceReply refused = c.get("/healthz");
    EXPECT_EQ(refused.status, 503);
    EXPECT_EQ(refused.body["error"]["type"], "overloaded");
  }
  ServiceClient c("http://127.0.0.1:" + std::to_string(port), {});
  int status = 0;
  for (int i = 0; i < 100 && status != 200; ++i, std::this_thread::sleep_for(50ms)) status = c.get("/healthz").status;
  EXPECT_EQ(status, 200);
  small.stop();
  serving.join();
}

// TLS: the server with TLS certificate and key options and the client library over https,
// verified against the test's own self-signed certificate.
TEST_F(ServerTest, LocalizesOverHttps) {
  const testing::TlsFiles files = testing::make_self_signed_certificate(testing::temp_dir("service_tls"), "127.0.0.1");
  ServerOptions options = small_server_options();
  options.limits.read_timeout_s = 10;
  options.tls_certificate = files.certificate;
  options.tls_private_key = files.key;
  RunningServer server(map_, options);
  const std::string url = "https://127.0.0.1:" + std::to_string(server.port());
  ClientOptions trusted;
  trusted.ca_file = files.certificate;
  ServiceClient client(url, trusted);
  const std::string name = "0005.jpg";
  const ServiceReply reply = client.localize(encoded(name), name, scene().camera(name), {});
  ASSERT_EQ(reply.status, 200) << reply.body.dump();
  EXPECT_TRUE(reply.body["localized"].get<bool>()) << reply.body.dump();
}

}  // namespace
}  // namespace obscura
