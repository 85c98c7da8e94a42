// The HTTP front end end to end: a real tcpcal server in process (gRPC and
// HTTP on 127.0.0.1, ephemeral ports, a real SQLite tool library), called
// over HTTP with cpp-httplib's client and over gRPC with tcpcal::Client,
// the answers compared field by field; /metrics parsed by the strict parser
// after known calls; the page's files.
#include "server/http_server.h"

#include <arpa/inet.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "server/http_api.h"
#include "server/http_lib.h"
#include "server/server.h"
#include "tests/prometheus_text.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_certs.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using google::protobuf::util::MessageDifferencer;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);

// The first problem of a dataset, as a request that saves it under (robot,
// tool).
v1::CalibrateRequest SaveOf(const std::string& csv, const std::string& robot,
                            const std::string& tool, const std::string& note) {
  absl::StatusOr<LogRequests> log = ReadLogRequests((kDatasets / csv).string());
  EXPECT_TRUE(log.ok()) << log.status();
  v1::CalibrateRequest request = log->requests.at(0);
  request.mutable_problem()->set_robot(robot);
  request.mutable_problem()->set_tool(tool);
  request.mutable_save()->set_save(true);
  request.mutable_save()->set_note(note);
  return request;
}

// The same request with every pose moved so that the TCP moves by delta_mm
// along the flange's x axis: p' = p - R (delta, 0, 0).
v1::CalibrateRequest Moved(v1::CalibrateRequest request, double delta_mm) {
  for (v1::Pose& pose : *request.mutable_problem()->mutable_poses()) {
    const v1::Quaternion& q = pose.quaternion();
    // The rotation's first column.
    const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
    const double r00 = 1 - 2 * (y * y + z * z);
    const double r10 = 2 * (x * y + w * z);
    const double r20 = 2 * (x * z - w * y);
    v1::Vector3* p = pose.mutable_position();
    p->set_x(p->x() - r00 * delta_mm);
    p->set_y(p->y() - r10 * delta_mm);
    p->set_z(p->z() - r20 * delta_mm);
  }
  return request;
}

template <typename Message>
Message FromJson(const std::string& json) {
  Message message;
  const auto status =
      google::protobuf::util::JsonStringToMessage(json, &message);
  EXPECT_TRUE(status.ok()) << status.ToString() << ": " << json;
  return message;
}

class HttpServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    config_.listen = "127.0.0.1:0";
    config_.db_path = (dir_.path() / "tools.db").string();
    config_.threads = 2;
    config_.http.listen = "127.0.0.1:0";
  }
  void TearDown() override {
    http_.reset();
    client_.reset();
    if (server_) server_->Shutdown(std::chrono::milliseconds(2000));
    server_.reset();
  }

  void Start() {
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    ASSERT_FALSE(server_->http_url().empty());
    ClientOptions options;
    options.address = server_->address();
    options.token = client_token_;
    client_ = std::make_unique<Client>(options);
    const std::string url = server_->http_url();
    http_ = std::make_unique<httplib::Client>(url.substr(0, url.size() - 1));
    http_->set_read_timeout(std::chrono::seconds(30));
  }

  // Three tools on two robots; r1/gripper twice, its second save moved by
  // 2 mm (over the 1 mm drift limit).
  void SaveFleet() {
    for (const v1::CalibrateRequest& request :
         {SaveOf("four_point.csv", "r1", "gripper", "first"),
          SaveOf("outliers_15pct.csv", "r2", "spindle", "with outliers"),
          SaveOf("twelve_noisy.csv", "r1", "torch", ""),
          Moved(SaveOf("four_point.csv", "r1", "gripper", "after the crash"),
                2.0)}) {
      absl::StatusOr<v1::CalibrateResponse> response =
          client_->Calibrate(request);
      ASSERT_TRUE(response.ok()) << response.status();
      ASSERT_TRUE(response->save().saved()) << response->save().reason();
    }
  }

  httplib::Result Get(const std::string& path,
                      const httplib::Headers& headers = {}) {
    httplib::Result result = http_->Get(path.c_str(), headers);
    EXPECT_TRUE(result) << path << ": " << httplib::to_string(result.error());
    return result;
  }

  testing::ScopedTempDir dir_{"tcpcal-http-test"};
  ServerConfig config_;
  std::string client_token_;  // the gRPC client's, with tokens on
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
  std::unique_ptr<httplib::Client> http_;
};

TEST_F(HttpServerTest, ListShowAndHistoryAreTheRecordsOfGrpc) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());

  absl::StatusOr<std::vector<v1::ToolRecord>> listed = client_->ListTools();
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_EQ(listed->size(), 3u);
  httplib::Result list = Get("/api/v1/tools");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(list->get_header_value("Content-Type"), "application/json");
  const v1::ListToolsResponse over_http =
      FromJson<v1::ListToolsResponse>(list->body);
  ASSERT_EQ(over_http.tools_size(), 3);
  v1::ListToolsResponse over_grpc;
  for (const v1::ToolRecord& r : *listed) *over_grpc.add_tools() = r;
  EXPECT_TRUE(MessageDifferencer::Equals(over_http, over_grpc))
      << over_http.DebugString() << "\nvs\n"
      << over_grpc.DebugString();
  // The JSON is the protobuf mapping of that very message, every field
  // printed, proto names.
  EXPECT_EQ(list->body, *ToApiJson(over_grpc));
  EXPECT_NE(list->body.find("\"rms_residual_mm\""), std::string::npos);
  EXPECT_NE(list->body.find("\"request_id\""), std::string::npos);
  // The list is a summary; the record keeps the residuals.
  for (const v1::ToolRecord& r : over_http.tools()) {
    EXPECT_EQ(r.residuals_size(), 0);
  }

  httplib::Result by_robot = Get("/api/v1/tools?robot=r1");
  ASSERT_TRUE(by_robot);
  absl::StatusOr<std::vector<v1::ToolRecord>> r1 = client_->ListTools("r1");
  ASSERT_TRUE(r1.ok());
  const v1::ListToolsResponse r1_http =
      FromJson<v1::ListToolsResponse>(by_robot->body);
  ASSERT_EQ(r1_http.tools_size(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(MessageDifferencer::Equals(r1_http.tools(i), r1->at(i)));
  }

  absl::StatusOr<v1::ToolRecord> shown = client_->GetTool("r1", "gripper");
  ASSERT_TRUE(shown.ok());
  httplib::Result show = Get("/api/v1/tools/r1/gripper");
  ASSERT_TRUE(show);
  EXPECT_EQ(show->status, 200);
  const v1::ToolRecord show_http = FromJson<v1::ToolRecord>(show->body);
  EXPECT_TRUE(MessageDifferencer::Equals(show_http, *shown))
      << show_http.DebugString() << "\nvs\n"
      << shown->DebugString();
  EXPECT_EQ(show_http.revision(), 2);
  EXPECT_TRUE(show_http.drift().exceeds_limit());
  EXPECT_NEAR(show_http.drift().distance_mm(), 2.0, 0.2);
  EXPECT_EQ(show_http.note(), "after the crash");
  EXPECT_EQ(show_http.residuals_size(), show_http.pose_count());

  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      client_->ToolHistory("r2", "spindle");
  ASSERT_TRUE(history.ok());
  httplib::Result h = Get("/api/v1/tools/r2/spindle/history");
  ASSERT_TRUE(h);
  const v1::ToolHistoryResponse h_http =
      FromJson<v1::ToolHistoryResponse>(h->body);
  ASSERT_EQ(h_http.records_size(), 1);
  EXPECT_TRUE(MessageDifferencer::Equals(h_http.records(0), history->at(0)));
  // outliers_15pct's planted mis-touches are flagged per pose.
  int outliers = 0;
  for (const v1::PoseResidual& r : h_http.records(0).residuals()) {
    outliers += r.outlier();
  }
  EXPECT_GT(outliers, 0);
  EXPECT_EQ(outliers,
            h_http.records(0).pose_count() - h_http.records(0).inlier_count());
}

// page_size and page_token are the RPC's: the same pages, the same
// next_page_token, as ListTools and ToolHistory over gRPC.
TEST_F(HttpServerTest, PagesAreTheRpcsPages) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());
  auto stub = v1::CalibrationService::NewStub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  v1::ListToolsRequest request;
  request.set_page_size(2);
  std::vector<v1::ToolRecord> pages;
  for (int page = 0; page < 3; ++page) {
    v1::ListToolsResponse grpc_page;
    grpc::ClientContext context;
    ASSERT_TRUE(stub->ListTools(&context, request, &grpc_page).ok());
    std::string path = "/api/v1/tools?page_size=2";
    if (!request.page_token().empty()) {
      path += "&page_token=" +
              httplib::detail::encode_query_param(request.page_token());
    }
    httplib::Result answer = Get(path);
    ASSERT_TRUE(answer);
    ASSERT_EQ(answer->status, 200) << answer->body;
    const v1::ListToolsResponse http_page =
        FromJson<v1::ListToolsResponse>(answer->body);
    EXPECT_TRUE(MessageDifferencer::Equals(http_page, grpc_page))
        << http_page.DebugString() << "\nvs\n"
        << grpc_page.DebugString();
    for (const v1::ToolRecord& r : http_page.tools()) pages.push_back(r);
    if (http_page.next_page_token().empty()) break;
    request.set_page_token(http_page.next_page_token());
  }
  absl::StatusOr<std::vector<v1::ToolRecord>> all = client_->ListTools();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(pages.size(), all->size());
  ASSERT_EQ(pages.size(), 3u);
  for (size_t i = 0; i < pages.size(); ++i) {
    EXPECT_TRUE(MessageDifferencer::Equals(pages[i], all->at(i))) << i;
  }
  // A history by pages of one revision.
  httplib::Result first = Get("/api/v1/tools/r1/gripper/history?page_size=1");
  ASSERT_TRUE(first);
  const v1::ToolHistoryResponse one =
      FromJson<v1::ToolHistoryResponse>(first->body);
  ASSERT_EQ(one.records_size(), 1);
  EXPECT_EQ(one.records(0).revision(), 1);
  ASSERT_FALSE(one.next_page_token().empty());
  httplib::Result second =
      Get("/api/v1/tools/r1/gripper/history?page_size=1&page_token=" +
          httplib::detail::encode_query_param(one.next_page_token()));
  ASSERT_TRUE(second);
  const v1::ToolHistoryResponse two =
      FromJson<v1::ToolHistoryResponse>(second->body);
  ASSERT_EQ(two.records_size(), 1);
  EXPECT_EQ(two.records(0).revision(), 2);
  // A token that is not one of the server's: the RPC's own error.
  httplib::Result bad = Get("/api/v1/tools?page_token=nonsense");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("\"status\":\"INVALID_ARGUMENT\""),
            std::string::npos)
      << bad->body;
}

// With --auth_tokens the API and /metrics need a token of role reader or
// above (401 without one or with an unknown one, naming the role), the
// page's files none. Every read needs reader, the lowest role, so no token
// the server knows is below the role of a GET: PERMISSION_DENIED -> 403 is
// the mapping of MapsGrpcCodesToHttpStatuses, and the page's answer to a
// 403 is the same token prompt as to a 401.
TEST_F(HttpServerTest, TokensGuardTheApiAndMetricsButNotThePagesFiles) {
  config_.auth_tokens_file = testing::WriteTestTokens(dir_.path());
  client_token_ = "operator-token-0123456789";
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());
  for (const std::string path :
       {"/api/v1/tools", "/api/v1/tools/r1/gripper",
        "/api/v1/tools/r1/gripper/history", "/api/v1/nothing", "/metrics"}) {
    for (const httplib::Headers& headers :
         {httplib::Headers{},
          httplib::Headers{{"Authorization", "Bearer not-a-token-of-ours"}},
          httplib::Headers{{"Authorization", "reader-token-0123456789"}}}) {
      httplib::Result refused = Get(path, headers);
      ASSERT_TRUE(refused);
      EXPECT_EQ(refused->status, 401) << path << ": " << refused->body;
      EXPECT_EQ(refused->get_header_value("WWW-Authenticate"),
                "Bearer realm=\"tcpcal\"");
      EXPECT_NE(refused->body.find("\"status\":\"UNAUTHENTICATED\""),
                std::string::npos)
          << refused->body;
      EXPECT_NE(refused->body.find("role reader"), std::string::npos)
          << refused->body;
    }
  }
  for (const std::string token :
       {"reader-token-0123456789", "operator-token-0123456789",
        "admin-token-0123456789"}) {
    const httplib::Headers bearer{{"Authorization", "Bearer " + token}};
    httplib::Result list = Get("/api/v1/tools", bearer);
    ASSERT_TRUE(list);
    EXPECT_EQ(list->status, 200) << list->body;
    EXPECT_EQ(FromJson<v1::ListToolsResponse>(list->body).tools_size(), 3);
    httplib::Result shown = Get("/api/v1/tools/r1/gripper", bearer);
    ASSERT_TRUE(shown);
    EXPECT_EQ(shown->status, 200);
    // Who saved it: the operator token's name.
    EXPECT_EQ(FromJson<v1::ToolRecord>(shown->body).saved_by(),
              "cell operator");
    httplib::Result metrics = Get("/metrics", bearer);
    ASSERT_TRUE(metrics);
    EXPECT_EQ(metrics->status, 200);
  }
  for (const std::string path : {"/", "/app.js", "/style.css"}) {
    httplib::Result page = Get(path);
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 200) << path;
  }
}

TEST_F(HttpServerTest, ErrorsAreJsonWithTheCodesAndMessagesOfGrpc) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());

  absl::StatusOr<v1::ToolRecord> grpc_missing = client_->GetTool("r1", "nope");
  ASSERT_TRUE(absl::IsNotFound(grpc_missing.status()));
  httplib::Result missing = Get("/api/v1/tools/r1/nope");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(missing->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(missing->body, ErrorJson(grpc::Status(
                               grpc::StatusCode::NOT_FOUND,
                               std::string(grpc_missing.status().message()))) +
                               "\n");
  EXPECT_NE(missing->body.find("\"code\":5,\"status\":\"NOT_FOUND\""),
            std::string::npos);

  httplib::Result history = Get("/api/v1/tools/nobody/nothing/history");
  ASSERT_TRUE(history);
  EXPECT_EQ(history->status, 404);
  EXPECT_NE(history->body.find("NOT_FOUND"), std::string::npos);

  httplib::Result route = Get("/api/v1/robots");
  ASSERT_TRUE(route);
  EXPECT_EQ(route->status, 404);
  EXPECT_NE(route->body.find("/api/v1/tools/{robot}/{tool}/history"),
            std::string::npos);

  httplib::Result unknown = Get("/api/v1/tools?rob=r1");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 400);
  EXPECT_NE(unknown->body.find("\"status\":\"INVALID_ARGUMENT\""),
            std::string::npos);
  EXPECT_NE(unknown->body.find("'rob': unknown; this call takes robot"),
            std::string::npos);

  httplib::Result twice = Get("/api/v1/tools?robot=r1&robot=r2");
  ASSERT_TRUE(twice);
  EXPECT_EQ(twice->status, 400);

  httplib::Result escape = Get("/api/v1/tools/r1/%zz");
  ASSERT_TRUE(escape);
  EXPECT_EQ(escape->status, 400);

  httplib::Result post = http_->Post("/api/v1/tools", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(post->get_header_value("Allow"), "GET, HEAD");
  EXPECT_NE(post->body.find("read-only"), std::string::npos);
  httplib::Result del = http_->Delete("/api/v1/tools/r1/gripper");
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 405);
  // Nothing was deleted.
  EXPECT_TRUE(client_->GetTool("r1", "gripper").ok());
}

TEST_F(HttpServerTest, NamesArePercentDecodedPathSegments) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const std::string robot = "cell 4/robot \"A\"";
  const std::string tool = "gun+ü";
  absl::StatusOr<v1::CalibrateResponse> saved =
      client_->Calibrate(SaveOf("four_point.csv", robot, tool, "odd names"));
  ASSERT_TRUE(saved.ok() && saved->save().saved());
  httplib::Result show =
      Get("/api/v1/tools/cell%204%2Frobot%20%22A%22/gun%2B%C3%BC");
  ASSERT_TRUE(show);
  ASSERT_EQ(show->status, 200) << show->body;
  const v1::ToolRecord record = FromJson<v1::ToolRecord>(show->body);
  EXPECT_EQ(record.robot(), robot);
  EXPECT_EQ(record.tool(), tool);
  httplib::Result history =
      Get("/api/v1/tools/cell%204%2Frobot%20%22A%22/gun%2B%C3%BC/history");
  ASSERT_TRUE(history);
  EXPECT_EQ(history->status, 200);
  httplib::Result list = Get("/api/v1/tools?robot=cell%204%2Frobot%20%22A%22");
  ASSERT_TRUE(list);
  EXPECT_EQ(FromJson<v1::ListToolsResponse>(list->body).tools_size(), 1);
}

TEST_F(HttpServerTest, AnUnchangedAnswerIsNotModified) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());
  httplib::Result first = Get("/api/v1/tools");
  ASSERT_TRUE(first);
  const std::string etag = first->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());
  httplib::Result again = Get("/api/v1/tools", {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  absl::StatusOr<v1::CalibrateResponse> saved =
      client_->Calibrate(SaveOf("metres.csv", "r8", "cutter", ""));
  ASSERT_TRUE(saved.ok() && saved->save().saved());
  httplib::Result changed = Get("/api/v1/tools", {{"If-None-Match", etag}});
  ASSERT_TRUE(changed);
  EXPECT_EQ(changed->status, 200);
  EXPECT_EQ(FromJson<v1::ListToolsResponse>(changed->body).tools_size(), 4);
}

TEST_F(HttpServerTest, ServesThePageFromTheBinary) {
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Result page = Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page->body.find("<script src=\"/app.js\""), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Security-Policy")
                .find("script-src 'self'"),
            std::string::npos);
  EXPECT_EQ(page->get_header_value("X-Content-Type-Options"), "nosniff");
  httplib::Result script = Get("/app.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_EQ(script->get_header_value("Content-Type"),
            "text/javascript; charset=utf-8");
  EXPECT_NE(script->body.find("/api/v1/tools"), std::string::npos);
  httplib::Result style = Get("/style.css");
  ASSERT_TRUE(style);
  EXPECT_EQ(style->status, 200);
  httplib::Result cached =
      Get("/app.js", {{"If-None-Match", script->get_header_value("ETag")}});
  ASSERT_TRUE(cached);
  EXPECT_EQ(cached->status, 304);
  httplib::Result missing = Get("/nothing.html");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
}

// After known calls, the counters say so; the text parses strictly.
TEST_F(HttpServerTest, MetricsCountKnownCallsAndParse) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_NO_FATAL_FAILURE(SaveFleet());  // 4 Calibrate with saves, 1 drift
  constexpr int kSolves = 5;
  for (int i = 0; i < kSolves; ++i) {
    v1::CalibrateRequest request = SaveOf("four_point.csv", "r9", "t", "");
    request.clear_save();
    ASSERT_TRUE(client_->Calibrate(request).ok());
  }
  ASSERT_TRUE(client_->Calibrate(SaveOf("spin_only.csv", "r5", "n", "")).ok());
  constexpr int kMissing = 3;
  for (int i = 0; i < kMissing; ++i) {
    EXPECT_TRUE(absl::IsNotFound(client_->GetTool("r1", "nope").status()));
  }
  ASSERT_TRUE(Get("/api/v1/tools"));  // one ListTools, through HTTP
  std::vector<v1::CalibrateRequest> batch;
  for (int i = 0; i < 7; ++i) {
    v1::CalibrateRequest request = SaveOf("four_point.csv", "rb", "t", "");
    request.clear_save();
    batch.push_back(request);
  }
  int answered = 0;
  ASSERT_TRUE(
      client_
          ->CalibrateBatch(
              batch, [&](int64_t, v1::CalibrateResponse&&) { ++answered; })
          .ok());
  ASSERT_EQ(answered, 7);

  const auto method = [](const std::string& name, const std::string& type) {
    return std::map<std::string, std::string>{
        {"grpc_service", "tcpcal.v1.CalibrationService"},
        {"grpc_method", name},
        {"grpc_type", type}};
  };
  const auto with_code = [&](const std::string& name, const std::string& code,
                             const std::string& type = "unary") {
    auto labels = method(name, type);
    labels["grpc_code"] = code;
    return labels;
  };
  // A stream is counted as handled in its reactor's OnDone, which gRPC may
  // run after the client has seen the stream's status: scrape until the
  // batch stream's end is counted (a bound, not a timing assertion).
  std::optional<httplib::Result> scrape;
  absl::StatusOr<testing::Exposition> m;
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (true) {
    scrape.emplace(Get("/metrics"));
    ASSERT_TRUE(*scrape);
    m = testing::ParsePrometheusText((*scrape)->body);
    ASSERT_TRUE(m.ok()) << m.status() << "\n" << (*scrape)->body;
    const absl::StatusOr<double> open = m->Value("tcpcal_open_streams");
    const absl::StatusOr<double> batches =
        m->Value("grpc_server_handled_total",
                 with_code("CalibrateBatch", "OK", "bidi_stream"));
    if ((open.ok() && *open == 0 && batches.ok() && *batches == 1) ||
        std::chrono::steady_clock::now() > give_up) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ((*scrape)->status, 200);
  EXPECT_EQ((*scrape)->get_header_value("Content-Type"),
            "text/plain; version=0.0.4; charset=utf-8");
  // 4 saving solves, 5 plain ones, 1 underdetermined.
  const int calibrates = 4 + kSolves + 1;
  EXPECT_EQ(
      *m->Value("grpc_server_started_total", method("Calibrate", "unary")),
      calibrates);
  EXPECT_EQ(
      *m->Value("grpc_server_handled_total", with_code("Calibrate", "OK")),
      calibrates);
  EXPECT_EQ(*m->Value("grpc_server_handling_seconds_count",
                      method("Calibrate", "unary")),
            calibrates);
  EXPECT_GT(*m->Value("grpc_server_handling_seconds_sum",
                      method("Calibrate", "unary")),
            0.0);
  EXPECT_EQ(*m->Value("grpc_server_started_total", method("GetTool", "unary")),
            kMissing);
  EXPECT_EQ(
      *m->Value("grpc_server_handled_total", with_code("GetTool", "NotFound")),
      kMissing);
  EXPECT_EQ(*m->Value("grpc_server_handled_total", with_code("GetTool", "OK")),
            0);
  EXPECT_EQ(
      *m->Value("grpc_server_handled_total", with_code("ListTools", "OK")), 1);
  EXPECT_EQ(*m->Value("grpc_server_handled_total",
                      with_code("CalibrateBatch", "OK", "bidi_stream")),
            1);
  EXPECT_EQ(*m->Value("tcpcal_problems_solved_total", {{"status", "OK"}}),
            4 + kSolves + 7);
  EXPECT_EQ(*m->Value("tcpcal_problems_solved_total",
                      {{"status", "UNDERDETERMINED"}}),
            1);
  EXPECT_EQ(*m->Value("tcpcal_tool_saves_total"), 4);
  EXPECT_EQ(*m->Value("tcpcal_drift_warnings_total"), 1);
  EXPECT_EQ(*m->Value("tcpcal_store_up"), 1);
  EXPECT_EQ(*m->Value("tcpcal_open_streams"), 0);
  EXPECT_EQ(*m->Value("tcpcal_pool_threads", {{"pool", "solver"}}), 2);
  EXPECT_EQ(*m->Value("tcpcal_pool_queued_tasks", {{"pool", "solver"}}), 0);
  EXPECT_GT(*m->Value("process_resident_memory_bytes"), 1 << 20);
  EXPECT_EQ(*m->Value("tcpcal_http_requests_total",
                      {{"handler", "api"}, {"code", "200"}}),
            1);
}

TEST_F(HttpServerTest, SavesAppearInTheApiAtOnce) {
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Result empty = Get("/api/v1/tools");
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->body, "{\"tools\":[],\"next_page_token\":\"\"}");
  ASSERT_TRUE(client_->Calibrate(SaveOf("four_point.csv", "r1", "g", "")).ok());
  ASSERT_TRUE(client_->DeleteTool("r1", "g", "retired").ok());
  httplib::Result history = Get("/api/v1/tools/r1/g/history");
  ASSERT_TRUE(history);
  const v1::ToolHistoryResponse h =
      FromJson<v1::ToolHistoryResponse>(history->body);
  ASSERT_EQ(h.records_size(), 2);
  EXPECT_EQ(h.records(1).kind(), v1::RECORD_KIND_DELETION);
  EXPECT_EQ(h.records(1).note(), "retired");
  httplib::Result show = Get("/api/v1/tools/r1/g");
  ASSERT_TRUE(show);
  EXPECT_EQ(show->status, 404);
  EXPECT_NE(show->body.find("was deleted at revision 2"), std::string::npos);
}

TEST(HttpServerStart, ANonLoopbackAddressWithoutTlsIsRefused) {
  testing::ScopedTempDir dir("tcpcal-http-test-remote");
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (dir.path() / "tools.db").string();
  for (const std::string address : {"0.0.0.0:0", "[::]:0", "10.1.2.3:8080"}) {
    config.http.listen = address;
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
    ASSERT_FALSE(server.ok()) << address;
    EXPECT_TRUE(absl::IsInvalidArgument(server.status()));
    EXPECT_NE(server.status().message().find("not a loopback address"),
              std::string::npos)
        << server.status();
    EXPECT_NE(server.status().message().find("TLS"), std::string::npos);
  }
  config.http.listen = "127.0.0.1:http";
  absl::StatusOr<std::unique_ptr<Server>> bad = Server::Start(config);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("port must be a number"),
            std::string::npos);
}

// A self-signed certificate for 127.0.0.1 (its own CA, for the server and
// as a client's), made with openssl in dir: {cert, key}; empty on failure.
std::pair<std::string, std::string> SelfSignedCertificate(
    const fs::path& dir, const std::string& name) {
  const std::string cert = (dir / (name + ".pem")).string();
  const std::string key = (dir / (name + ".key")).string();
  const testing::CommandRun run = testing::RunCommand(
      "/usr/bin/openssl",
      "req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes "
      "-days 2 -subj /CN=" +
          name + " -addext subjectAltName=IP:127.0.0.1 -keyout '" + key +
          "' -out '" + cert + "'");
  EXPECT_EQ(run.code, 0) << run.err;
  if (run.code != 0) return {};
  return {cert, key};
}

// With a certificate, HTTP is HTTPS: a client that trusts it is answered, a
// plaintext one is not; with client CAs, a client certificate is required.
// Over TLS a non-loopback address may be served.
TEST(HttpServerStart, ServesTlsAndMutualTlsWithTheServersCertificate) {
  testing::ScopedTempDir dir("tcpcal-http-test-tls");
  ASSERT_TRUE(dir.ok()) << dir.error();
  const auto [cert, key] = SelfSignedCertificate(dir.path(), "server");
  const auto [client_cert, client_key] =
      SelfSignedCertificate(dir.path(), "cell4");
  ASSERT_FALSE(cert.empty());
  ASSERT_FALSE(client_cert.empty());
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (dir.path() / "tools.db").string();
  config.http.listen = "127.0.0.1:0";
  config.tls_cert_file = cert;
  config.tls_key_file = key;
  {
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    const std::string url = (*server)->http_url();
    ASSERT_EQ(url.rfind("https://127.0.0.1:", 0), 0u) << url;
    const int port = std::stoi(url.substr(url.rfind(':') + 1));
    httplib::SSLClient tls("127.0.0.1", port);
    tls.set_ca_cert_path(cert.c_str());
    tls.enable_server_certificate_verification(true);
    httplib::Result answer = tls.Get("/api/v1/tools");
    ASSERT_TRUE(answer) << httplib::to_string(answer.error());
    EXPECT_EQ(answer->status, 200);
    EXPECT_NE(answer->body.find("\"tools\""), std::string::npos);
    // A client that does not trust the certificate refuses the server...
    httplib::SSLClient stranger("127.0.0.1", port);
    stranger.set_ca_cert_path(client_cert.c_str());
    stranger.enable_server_certificate_verification(true);
    EXPECT_FALSE(stranger.Get("/api/v1/tools"));
    // ... and a plaintext request gets no HTTP answer.
    httplib::Client plain("127.0.0.1", port);
    plain.set_read_timeout(std::chrono::seconds(5));
    httplib::Result cleartext = plain.Get("/api/v1/tools");
    EXPECT_FALSE(cleartext && cleartext->status == 200);
    (*server)->Shutdown(std::chrono::milliseconds(1000));
  }
  config.tls_client_ca_file = client_cert;
  config.http.listen = "0.0.0.0:0";  // allowed over TLS
  {
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    const std::string url = (*server)->http_url();
    const int port = std::stoi(url.substr(url.rfind(':') + 1));
    httplib::SSLClient anonymous("127.0.0.1", port);
    anonymous.set_ca_cert_path(cert.c_str());
    anonymous.enable_server_certificate_verification(true);
    EXPECT_FALSE(anonymous.Get("/api/v1/tools"))
        << "answered without a client certificate";
    httplib::SSLClient cell("127.0.0.1", port, client_cert, client_key);
    cell.set_ca_cert_path(cert.c_str());
    cell.enable_server_certificate_verification(true);
    httplib::Result answer = cell.Get("/metrics");
    ASSERT_TRUE(answer) << httplib::to_string(answer.error());
    EXPECT_EQ(answer->status, 200);
    (*server)->Shutdown(std::chrono::milliseconds(1000));
  }
  // Files that do not load, and a certificate without its key, say so (the
  // HTTP front end's own checks; the gRPC port has its own).
  metrics::Registry registry;
  HttpConfig http;
  http.listen = "127.0.0.1:0";
  http.tls_cert_file = cert;
  http.tls_key_file = client_key;  // another certificate's key
  const auto channel =
      grpc::CreateChannel("127.0.0.1:1", grpc::InsecureChannelCredentials());
  absl::StatusOr<std::unique_ptr<HttpServer>> mismatched =
      HttpServer::Start(http, channel, &registry);
  ASSERT_FALSE(mismatched.ok());
  EXPECT_TRUE(absl::IsInvalidArgument(mismatched.status()))
      << mismatched.status();
  EXPECT_NE(mismatched.status().message().find(cert), std::string::npos)
      << mismatched.status();
  http.tls_key_file.clear();
  absl::StatusOr<std::unique_ptr<HttpServer>> keyless =
      HttpServer::Start(http, channel, &registry);
  ASSERT_FALSE(keyless.ok());
  EXPECT_NE(keyless.status().message().find("private key"), std::string::npos)
      << keyless.status();
}

TEST(HttpServerStart, ASecondServerOnTheSamePortIsRefused) {
  testing::ScopedTempDir dir("tcpcal-http-test-port");
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (dir.path() / "a.db").string();
  config.http.listen = "127.0.0.1:0";
  absl::StatusOr<std::unique_ptr<Server>> first = Server::Start(config);
  ASSERT_TRUE(first.ok()) << first.status();
  const std::string url = (*first)->http_url();
  const std::string port =
      url.substr(url.rfind(':') + 1, url.size() - url.rfind(':') - 2);
  config.db_path = (dir.path() / "b.db").string();
  config.http.listen = "127.0.0.1:" + port;
  absl::StatusOr<std::unique_ptr<Server>> second = Server::Start(config);
  ASSERT_FALSE(second.ok());
  EXPECT_TRUE(absl::IsUnavailable(second.status()));
  EXPECT_NE(second.status().message().find("127.0.0.1:" + port),
            std::string::npos)
      << second.status();
  EXPECT_NE(second.status().message().find("in use"), std::string::npos);
  (*first)->Shutdown(std::chrono::milliseconds(1000));
}

// More idle connections than threads and queue: the listener serves the
// overflow itself, and a request still gets its answer once the idle ones
// time out. Nothing hangs, and shutting down with connections open returns.
TEST(HttpServerStart, IdleConnectionsBeyondThePoolDoNotWedgeTheServer) {
  testing::ScopedTempDir dir("tcpcal-http-test-idle");
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (dir.path() / "tools.db").string();
  config.http.listen = "127.0.0.1:0";
  config.http.threads = 1;
  config.http.max_queued_connections = 0;
  config.http.io_timeout = std::chrono::seconds(1);
  config.http.keep_alive_timeout = std::chrono::seconds(1);
  absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string url = (*server)->http_url();
  const int port = std::stoi(url.substr(url.rfind(':') + 1));
  std::vector<int> idle;
  for (int i = 0; i < 3; ++i) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(
        connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    idle.push_back(fd);
  }
  httplib::Client client(url.substr(0, url.size() - 1));
  client.set_connection_timeout(std::chrono::seconds(30));
  client.set_read_timeout(std::chrono::seconds(30));
  httplib::Result answer = client.Get("/api/v1/tools");
  ASSERT_TRUE(answer) << httplib::to_string(answer.error());
  EXPECT_EQ(answer->status, 200);
  (*server)->Shutdown(std::chrono::milliseconds(1000));
  for (int fd : idle) close(fd);
}

TEST(HttpAddress, LoopbackHostsAndHostPortSplitting) {
  for (const char* host :
       {"127.0.0.1", "127.1.2.3", "localhost", "LocalHost", "::1", "[::1]"}) {
    EXPECT_TRUE(IsLoopbackHost(host)) << host;
  }
  for (const char* host : {"0.0.0.0", "::", "10.0.0.1", "128.0.0.1", "127.0.0",
                           "127.0.0.256", "example.com", ""}) {
    EXPECT_FALSE(IsLoopbackHost(host)) << host;
  }
  std::string host;
  int port = 0;
  ASSERT_TRUE(SplitHostPort("[::1]:8080", &host, &port).ok());
  EXPECT_EQ(host, "::1");
  EXPECT_EQ(port, 8080);
  ASSERT_TRUE(SplitHostPort("127.0.0.1:0", &host, &port).ok());
  EXPECT_EQ(port, 0);
  EXPECT_FALSE(SplitHostPort("127.0.0.1", &host, &port).ok());
  EXPECT_FALSE(SplitHostPort("::1:80", &host, &port).ok());
  EXPECT_FALSE(SplitHostPort("127.0.0.1:70000", &host, &port).ok());
  EXPECT_FALSE(SplitHostPort("127.0.0.1:-1", &host, &port).ok());
}

TEST(HttpApi, RoutesPathsAndFillsRequestsFromTheQuery) {
  absl::StatusOr<ApiRoute> list = RouteApiPath("/api/v1/tools");
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->call, ApiCall::kListTools);
  absl::StatusOr<ApiRoute> show = RouteApiPath("/api/v1/tools/r%2F1/g%20x");
  ASSERT_TRUE(show.ok());
  EXPECT_EQ(show->call, ApiCall::kGetTool);
  EXPECT_EQ(show->robot, "r/1");
  EXPECT_EQ(show->tool, "g x");
  absl::StatusOr<ApiRoute> history = RouteApiPath("/api/v1/tools/r/g/history");
  ASSERT_TRUE(history.ok());
  EXPECT_EQ(history->call, ApiCall::kToolHistory);
  EXPECT_TRUE(absl::IsNotFound(RouteApiPath("/api/v1/tools/r").status()));
  EXPECT_TRUE(absl::IsNotFound(RouteApiPath("/api/v1/tools/r/g/x").status()));
  EXPECT_TRUE(absl::IsNotFound(RouteApiPath("/api/v2/tools").status()));
  EXPECT_TRUE(absl::IsNotFound(RouteApiPath("/api/v1/toolsx").status()));
  EXPECT_TRUE(
      absl::IsInvalidArgument(RouteApiPath("/api/v1/tools//g").status()));
  EXPECT_TRUE(
      absl::IsInvalidArgument(RouteApiPath("/api/v1/tools/r/%4").status()));

  v1::ListToolsRequest request;
  EXPECT_TRUE(FillFromQuery({{"robot", "r1"}}, {}, &request).ok());
  EXPECT_EQ(request.robot(), "r1");
  const grpc::Status unknown = FillFromQuery({{"page", "2"}}, {}, &request);
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(unknown.error_message().find("'page': unknown"), std::string::npos);
  v1::GetToolRequest get;
  EXPECT_FALSE(FillFromQuery({{"robot", "r1"}}, {"robot", "tool"}, &get).ok());
  // Numbers, booleans and enums are parsed, by their proto names.
  v1::SolveOptions options;
  EXPECT_TRUE(FillFromQuery({{"loss", "LOSS_HUBER"}, {"sigma_mm", "0.25"}}, {},
                            &options)
                  .ok());
  EXPECT_EQ(options.loss(), v1::LOSS_HUBER);
  EXPECT_EQ(options.sigma_mm(), 0.25);
  EXPECT_FALSE(FillFromQuery({{"loss", "huber"}}, {}, &options).ok());
  EXPECT_FALSE(FillFromQuery({{"sigma_mm", "x"}}, {}, &options).ok());
  v1::GroupEstimate group;
  EXPECT_TRUE(
      FillFromQuery({{"group", "7"}, {"observable", "true"}}, {}, &group).ok());
  EXPECT_EQ(group.group(), 7);
  EXPECT_TRUE(group.observable());
  EXPECT_FALSE(FillFromQuery({{"group", "7.5"}}, {}, &group).ok());
  EXPECT_FALSE(FillFromQuery({{"observable", "yes"}}, {}, &group).ok());
  EXPECT_FALSE(FillFromQuery({{"tcp", "1"}}, {}, &group).ok());
}

TEST(HttpApi, TheJsonCachePrintsWhatThePrinterPrints) {
  v1::ListToolsResponse list;
  for (int i = 0; i < 5; ++i) {
    v1::ToolRecord* r = list.add_tools();
    r->set_robot(i % 2 ? "r\"1\"" : "r\\2 \u00fc \"tools\":[]");
    r->set_tool(absl::StrCat("tool ", i));
    r->set_revision(i + 1);
    r->mutable_tcp()->set_x(0.1 * i);
    r->add_tcp_covariance(1e-3);
    r->set_note("line\nbreak");
    v1::PoseResidual* residual = r->add_residuals();
    residual->set_index(i);
    residual->set_outlier(i == 3);
  }
  JsonCache cache;
  for (int round = 0; round < 2; ++round) {
    absl::StatusOr<std::string> cached = cache.ToJson(list, "tools");
    ASSERT_TRUE(cached.ok());
    EXPECT_EQ(*cached, *ToApiJson(list));
  }
  EXPECT_EQ(cache.misses(), 5u);
  EXPECT_EQ(cache.hits(), 5u);
  EXPECT_EQ(*cache.ToJson(v1::ListToolsResponse(), "tools"),
            "{\"tools\":[],\"next_page_token\":\"\"}");
  v1::ToolHistoryResponse history;
  *history.add_records() = list.tools(0);
  history.mutable_records(0)->set_kind(v1::RECORD_KIND_DELETION);
  EXPECT_EQ(*cache.ToJson(history, "records"), *ToApiJson(history));
  // Anything but a repeated message field is printed as a whole.
  EXPECT_EQ(*cache.ToJson(list.tools(0), "tcp_covariance"),
            *ToApiJson(list.tools(0)));
  // A cache too small for anything still prints right.
  JsonCache tiny(16);
  EXPECT_EQ(*tiny.ToJson(list, "tools"), *ToApiJson(list));
  EXPECT_EQ(*tiny.ToJson(list, "tools"), *ToApiJson(list));
  EXPECT_EQ(tiny.hits(), 0u);
}

TEST(HttpApi, MapsGrpcCodesToHttpStatuses) {
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::OK), 200);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::INVALID_ARGUMENT), 400);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::UNAUTHENTICATED), 401);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::PERMISSION_DENIED), 403);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::NOT_FOUND), 404);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::RESOURCE_EXHAUSTED), 429);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::UNAVAILABLE), 503);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::DEADLINE_EXCEEDED), 504);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::INTERNAL), 500);
  EXPECT_EQ(
      ErrorJson(grpc::Status(grpc::StatusCode::NOT_FOUND, "no \"tool\"\n\\")),
      "{\"code\":5,\"status\":\"NOT_FOUND\",\"message\":"
      "\"no \\\"tool\\\"\\n\\\\\"}");
}

}  // namespace
}  // namespace tcpcal
