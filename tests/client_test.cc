// tcpcal::Client's pieces that need no server: the gRPC target made of an
// address list, and request ids.
#include "client/client.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace tcpcal {
namespace {

TEST(ChannelTarget, OneAddressOrASchemeIsKeptAsItIs) {
  EXPECT_EQ(*ChannelTarget("127.0.0.1:50051"), "127.0.0.1:50051");
  EXPECT_EQ(*ChannelTarget(" tcpcal.plant4:50051 "), "tcpcal.plant4:50051");
  EXPECT_EQ(*ChannelTarget("dns:///tcpcal.plant4:50051"),
            "dns:///tcpcal.plant4:50051");
  EXPECT_EQ(*ChannelTarget("ipv4:10.0.0.5:1,10.0.0.6:2"),
            "ipv4:10.0.0.5:1,10.0.0.6:2");
  EXPECT_EQ(*ChannelTarget("unix:/run/tcpcal.sock"), "unix:/run/tcpcal.sock");
}

TEST(ChannelTarget, AListBecomesAnAddressListOfOneFamily) {
  EXPECT_EQ(*ChannelTarget("127.0.0.1:5001,127.0.0.1:5002, 10.1.2.3:5003"),
            "ipv4:127.0.0.1:5001,127.0.0.1:5002,10.1.2.3:5003");
  EXPECT_EQ(*ChannelTarget("[::1]:5001,[::1]:5002"),
            "ipv6:[::1]:5001,[::1]:5002");
  // Host names are resolved; localhost has an IPv4 address on every Debian.
  EXPECT_EQ(*ChannelTarget("localhost:5001,127.0.0.1:5002"),
            "ipv4:127.0.0.1:5001,127.0.0.1:5002");
  absl::StatusOr<std::string> mixed = ChannelTarget("127.0.0.1:1,[::1]:2");
  EXPECT_EQ(mixed.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(mixed.status().message().find("one family"), std::string::npos)
      << mixed.status();
}

TEST(ChannelTarget, MalformedListsNameTheEntry) {
  EXPECT_EQ(ChannelTarget("").status().code(),
            absl::StatusCode::kInvalidArgument);
  absl::StatusOr<std::string> empty = ChannelTarget("127.0.0.1:1,,h:2");
  EXPECT_EQ(empty.status().message(),
            "server address '127.0.0.1:1,,h:2': entry 2 is empty");
  for (const std::string bad :
       {"127.0.0.1:1,host", "127.0.0.1:1,host:0", "127.0.0.1:1,host:99999",
        "127.0.0.1:1,::1:5", "127.0.0.1:1,host:port"}) {
    absl::StatusOr<std::string> target = ChannelTarget(bad);
    EXPECT_EQ(target.status().code(), absl::StatusCode::kInvalidArgument)
        << bad;
    EXPECT_NE(target.status().message().find("is not HOST:PORT"),
              std::string::npos)
        << target.status();
  }
  absl::StatusOr<std::string> unknown =
      ChannelTarget("127.0.0.1:1,no-such-host.invalid:2");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(
      unknown.status().message().find("cannot resolve 'no-such-host.invalid'"),
      std::string::npos)
      << unknown.status();
}

TEST(Client, AnUnusableAddressFailsEveryCallWithItsReason) {
  ClientOptions options;
  options.address = "127.0.0.1:1,,127.0.0.1:2";
  Client client(options);
  for (const absl::Status& status :
       {client.WaitForReady(std::chrono::milliseconds(10)),
        client.GetTool("r", "t").status(),
        client.CalibrateBatch({v1::CalibrateRequest()},
                              [](int64_t, v1::CalibrateResponse&&) {})}) {
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_NE(status.message().find("entry 2 is empty"), std::string::npos);
  }
}

TEST(NewRequestId, IsAVersion4UuidAndNeverRepeats) {
  std::set<std::string> ids;
  for (int i = 0; i < 10000; ++i) {
    const std::string id = NewRequestId();
    ASSERT_EQ(id.size(), 36u) << id;
    for (int dash : {8, 13, 18, 23}) ASSERT_EQ(id[dash], '-') << id;
    ASSERT_EQ(id[14], '4') << id;
    ASSERT_NE(std::string("89ab").find(id[19]), std::string::npos) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 10000u);
}

}  // namespace
}  // namespace tcpcal
