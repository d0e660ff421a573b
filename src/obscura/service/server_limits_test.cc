// Issue 18's hostile requests against the service: compressed, chunked and lengthless
// bodies, slow senders and idle connections, a second server on the same port, lengths,
// URLs and headers out of range, JPEGs sent to lossless schemes.

#include "obscura/service/server_test_fixture.h"

namespace obscura {
namespace {

class ServerLimitsTest : public ServerTest {};

// Issue 18, defect 1: a gzip body was inflated without a limit (573 KiB took the server
// from 475 to 3,135 MiB). Encoded bodies are refused from the head.
TEST_F(ServerLimitsTest, CompressedBodiesAreRefusedBeforeInflating) {
  RunningServer server(map_, small_server_options());
  const std::string bomb = gzip(std::string(16 << 20, 'A'));  // 16 MiB in ~16 KiB
  ASSERT_LT(bomb.size(), 64u << 10);
  const std::string request = "POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                              "boundary=b\r\nContent-Encoding: gzip\r\nContent-Length: " +
                              std::to_string(bomb.size()) + "\r\n\r\n" + bomb;
  const std::string response = round_trip(server.port(), request);
  EXPECT_EQ(status_of(response), 415) << response.substr(0, 300);
  EXPECT_EQ(error_type_of(response), "unsupported_media_type");
  EXPECT_NE(response.find("Content-Encoding"), std::string::npos) << response;
}

// Issue 18, defect 2: chunked bodies ignored --max-request-bytes (300 MiB accepted) and
// a POST without Content-Length was read until the client closed.
TEST_F(ServerLimitsTest, ChunkedBodiesAndBodiesWithoutLengthAreBounded) {
  RunningServer server(map_, small_server_options());  // 1 MiB
  {
    RawConnection connection(server.port());
    ASSERT_TRUE(connection.connected());
    connection.send("POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                    "boundary=b\r\nTransfer-Encoding: chunked\r\n\r\n");
    std::string part = "--b\r\nContent-Disposition: form-data; name=\"image\"; filename=\"q\"\r\n\r\n";
    connection.send(fmt::format("{:x}\r\n{}\r\n", part.size(), part));
    const std::string chunk(64 << 10, 'x');
    for (int i = 0; i < 48; ++i) connection.send(fmt::format("{:x}\r\n{}\r\n", chunk.size(), chunk));  // 3 MiB
    connection.send("0\r\n\r\n");
    const std::string response = connection.receive_all();
    EXPECT_EQ(status_of(response), 413) << response.substr(0, 300);
    EXPECT_EQ(error_type_of(response), "payload_too_large");
  }
  {
    // No length and no chunked: answered at once, not after the client closes.
    RawConnection connection(server.port());
    ASSERT_TRUE(connection.connected());
    connection.send("POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                    "boundary=b\r\n\r\n--b\r\n");
    const std::string response = connection.receive_all();
    EXPECT_EQ(status_of(response), 411) << response.substr(0, 300);
    EXPECT_EQ(error_type_of(response), "length_required");
  }
  // A body on an endpoint that takes none is not read either.
  const std::string response = round_trip(
      server.port(), "POST /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n10\r\n");
  EXPECT_EQ(status_of(response), 404) << response.substr(0, 300);
}

// Issue 18, defect 3: threads + queue + 1 connections sending a byte a second (or ~100
// idle ones) left /healthz and /v1/localize unanswered, and --read-timeout never cut
// a sender that keeps trickling.
TEST_F(ServerLimitsTest, SlowSendersAreCutAtTheDeadlineAndNeverKeepOthersFromAnAnswer) {
  RunningServer server(map_, small_server_options());  // 1 worker, 1 waiting, 1 s to send a request
  const auto start = std::chrono::steady_clock::now();
  constexpr int kTricklers = 5;
  std::vector<int> statuses(kTricklers, 0);
  std::vector<double> seconds(kTricklers, 0);
  std::vector<std::thread> tricklers;
  for (int t = 0; t < kTricklers; ++t) {
    tricklers.emplace_back([&, t] {
      RawConnection connection(server.port());
      connection.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ");
      // One byte every 100 ms for up to 4 s: each read is quick, the request never ends.
      for (int i = 0; i < 40 && std::chrono::steady_clock::now() - start < 4s; ++i) {
        connection.send("a");
        std::this_thread::sleep_for(100ms);
        if (connection.answered()) break;
      }
      const std::string response = connection.receive_all();
      statuses[t] = status_of(response);
      seconds[t] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    });
  }
  std::this_thread::sleep_for(300ms);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 100; ++i) idle.push_back(std::make_unique<RawConnection>(server.port()));
  ClientOptions quick;
  quick.timeout_s = 2;
  quick.connect_timeout_s = 2;
  for (const std::string path : {"/healthz", "/v1/map"}) {
    ServiceClient client(server.url(), quick);
    const ServiceReply reply = client.get(path);  // throws when no answer comes
    EXPECT_TRUE(reply.status == 200 || reply.status == 503) << path << " " << reply.status;
  }
  for (std::thread& thread : tricklers) thread.join();
  int cut = 0;
  for (int t = 0; t < kTricklers; ++t) {
    EXPECT_TRUE(statuses[t] == 408 || statuses[t] == 503) << t << ": " << statuses[t];
    if (statuses[t] == 408) {
      ++cut;
      EXPECT_LT(seconds[t], 3.5) << "cut by the 1 s deadline, not by the end of the trickle";
    }
  }
  EXPECT_GE(cut, 1);
  idle.clear();
  ServiceClient client(server.url(), quick);
  int status = 0;
  for (int i = 0; i < 100 && status != 200; ++i, std::this_thread::sleep_for(50ms)) status = client.get("/healthz").status;
  EXPECT_EQ(status, 200);
}

// Issue 18, defect 5: a second server on a port in use started (SO_REUSEPORT) and the
// kernel split the connections between the two.
TEST_F(ServerLimitsTest, SecondServerOnAPortInUseFailsWithPortInUse) {
  RunningServer first(map_, small_server_options());
  ServerOptions options = small_server_options();
  options.port = first.port();
  LocalizationServer second(map_, {testing::shared_models_dir(), std::nullopt}, options);
  try {
    second.bind();
    ADD_FAILURE() << "a second server bound port " << first.port();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("port in use"), std::string::npos) << e.what();
  }
}

// Issue 18, defect 7: Content-Length -5 was a 413, a long URL a 413 saying "HTTP 414",
// a 10 KB header a 400 saying "truncated multipart", camera width 1e400 a 500.
TEST_F(ServerLimitsTest, BadLengthsLongUrlsAndLongHeadersGetTheirOwnStatus) {
  const std::string head = "Host: 127.0.0.1\r\nAuthorization: Bearer " + kApiKey + "\r\n";
  const std::string negative = round_trip(
      port_, "POST /v1/localize HTTP/1.1\r\n" + head +
                 "Content-Type: multipart/form-data; boundary=b\r\nContent-Length: -5\r\n\r\n");
  EXPECT_EQ(status_of(negative), 400) << negative.substr(0, 300);
  EXPECT_NE(negative.find("Content-Length"), std::string::npos) << negative;

  const std::string long_url = round_trip(port_, "GET /healthz?" + std::string(10000, 'a') + " HTTP/1.1\r\n" + head + "\r\n");
  EXPECT_EQ(status_of(long_url), 414) << long_url.substr(0, 300);
  EXPECT_EQ(error_type_of(long_url), "uri_too_long");
  const std::string longer_url =
      round_trip(port_, "GET /healthz?" + std::string(200000, 'a') + " HTTP/1.1\r\n" + head + "\r\n");
  EXPECT_EQ(status_of(longer_url), 414) << longer_url.substr(0, 300);

  const std::string long_header =
      round_trip(port_, "GET /healthz HTTP/1.1\r\n" + head + "X-Long: " + std::string(10000, 'a') + "\r\n\r\n");
  EXPECT_EQ(status_of(long_header), 431) << long_header.substr(0, 300);
  EXPECT_EQ(error_type_of(long_header), "headers_too_large");
  std::string many_headers = "GET /healthz HTTP/1.1\r\n" + head;
  for (int i = 0; i < 2000; ++i) many_headers += "X-H" + std::to_string(i) + ": " + std::string(60, 'a') + "\r\n";
  const std::string too_many = round_trip(port_, many_headers + "\r\n");
  EXPECT_EQ(status_of(too_many), 431) << too_many.substr(0, 300);

  const std::string name = "0005.jpg";
  const EncodedQuery good = encoded(name);
  nlohmann::json query = query_json(name, scene().camera(name), {});
  std::string query_text = query.dump();
  const std::string width = "\"width\":" + std::to_string(scene().camera(name).width);
  query_text.replace(query_text.find(width), width.size(), "\"width\":1e400");
  const std::string body =
      multipart_body({{"image", good.image, "image/png"}, {"query", query_text, "application/json"}}, "b");
  const std::string huge_width = round_trip(port_, post_request(body, "multipart/form-data; boundary=b", body.size()));
  EXPECT_EQ(status_of(huge_width), 400) << huge_width.substr(0, 300);
}

// Issue 18, defect 4: a progressive JPEG with 2,000 scans cost a worker 49 s, decoded
// before the scheme check. A JPEG sent to a lossless scheme is refused undecoded.
TEST_F(ServerLimitsTest, JpegToALosslessSchemeIsRefusedBeforeDecoding) {
  const std::string name = "0005.jpg";
  cv::Mat photo = read_image(scene().image(name));
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", photo, jpeg, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  std::string bytes(jpeg.begin(), jpeg.end());
  // Repeat the last scan until the file holds thousands of them.
  const size_t last_scan = bytes.rfind("\xFF\xDA");
  const std::string scan = bytes.substr(last_scan, bytes.size() - 2 - last_scan);
  std::string many = bytes.substr(0, bytes.size() - 2);
  for (int i = 0; i < 2000 && many.size() < (8u << 20); ++i) many += scan;
  many += "\xFF\xD9";
  const std::string camera_json = query_json(name, scene().camera(name), {}).dump();
  const std::string body =
      multipart_body({{"image", many, "image/jpeg"}, {"query", camera_json, "application/json"}}, "b");
  const std::string response = round_trip(port_, post_request(body, "multipart/form-data; boundary=b", body.size()));
  EXPECT_EQ(status_of(response), 422) << response.substr(0, 400);
  EXPECT_NE(response.find("it is a JPEG"), std::string::npos) << response.substr(0, 400);
}

}  // namespace
}  // namespace obscura
