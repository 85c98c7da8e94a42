// The tool library and robot-model library: the suite StoreTest runs
// unchanged against both stores, SQLite on real files and PostgreSQL on a
// real server this process starts (PostgresCluster, once, stopped at the
// end): durability across reopen, history, deletion, ordering, idempotent
// saves, concurrency from threads, from two stores on one database and from
// processes, and refused input. SqliteStoreTest and PostgresStoreTest hold
// what only one of them has: files, WAL and PRAGMAs; URIs, schemas, the
// server going away.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "store/open_store.h"
#include "store/postgres_store.h"
#include "store/sqlite_store.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using ::google::protobuf::util::MessageDifferencer;

// A direct SQLite connection, to look at the file behind the store's back.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK) << path;
  }
  ~RawDb() { sqlite3_close(db_); }
  void Exec(const std::string& sql) {
    char* message = nullptr;
    EXPECT_EQ(sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message),
              SQLITE_OK)
        << sql << ": " << (message ? message : "");
    sqlite3_free(message);
  }
  // The first column of the first row, as text ("" when no row).
  std::string Query(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr),
              SQLITE_OK)
        << sql << ": " << sqlite3_errmsg(db_);
    std::string value;
    if (stmt && sqlite3_step(stmt) == SQLITE_ROW) {
      const unsigned char* text = sqlite3_column_text(stmt, 0);
      value = text ? reinterpret_cast<const char*>(text) : "";
    }
    sqlite3_finalize(stmt);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

// The current test's name, e.g. "StoreTest.SaveThenGet".
std::string TestName() {
  const ::testing::TestInfo* info =
      ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "." + info->name();
}

// The PostgreSQL server of this test process: started by the first test
// that needs it, stopped when the tests are over (also after failures; the
// cluster's parent-death signal covers a crash).
class PostgresEnvironment : public ::testing::Environment {
 public:
  static testing::PostgresCluster& Cluster() {
    if (!cluster_) cluster_ = std::make_unique<testing::PostgresCluster>();
    return *cluster_;
  }
  void TearDown() override { cluster_.reset(); }

 private:
  static std::unique_ptr<testing::PostgresCluster> cluster_;
};
std::unique_ptr<testing::PostgresCluster> PostgresEnvironment::cluster_;
::testing::Environment* const kPostgresEnvironment =
    ::testing::AddGlobalTestEnvironment(new PostgresEnvironment);

enum class Backend { kSqlite, kPostgres };

std::string BackendName(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::kSqlite ? "Sqlite" : "Postgres";
}

// A fresh database for one test: an SQLite file in a temporary folder, or a
// schema of its own on the PostgreSQL server (the URI's search_path).
class StoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    ASSERT_TRUE(tmp_.ok()) << tmp_.error();
    dir_ = tmp_.path();
    if (GetParam() == Backend::kSqlite) {
      db_ = (dir_ / "tools.db").string();
      return;
    }
    testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
    ASSERT_TRUE(cluster.ok()) << cluster.error();
    std::string error;
    schema_ = cluster.CreateSchema(TestName(), &error);
    ASSERT_FALSE(schema_.empty()) << error;
    db_ = cluster.Uri(schema_);
  }

  std::unique_ptr<Store> Open() { return Open(db_); }
  static std::unique_ptr<Store> Open(const std::string& db) {
    absl::StatusOr<std::unique_ptr<Store>> store = OpenStore(db);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }

  // The first column of the first row of sql, run on a connection of its
  // own, behind the store's back.
  std::string Raw(const std::string& sql) {
    if (GetParam() == Backend::kSqlite) return RawDb(db_).Query(sql);
    std::string error;
    const std::string value = PostgresEnvironment::Cluster().Query(
        "SET search_path TO " + schema_ + "; " + sql, &error);
    EXPECT_TRUE(error.empty()) << error;
    return value;
  }

  // "ok" when the database is intact: SQLite's integrity check; for
  // PostgreSQL, every tool's head row names its latest record.
  std::string Intact() {
    if (GetParam() == Backend::kSqlite) return Raw("PRAGMA integrity_check");
    const std::string bad =
        Raw("SELECT count(*) FROM tool_heads AS h WHERE h.revision <> "
            "(SELECT max(revision) FROM tool_records AS r "
            "WHERE r.robot = h.robot AND r.tool = h.tool)");
    return bad == "0" ? "ok" : bad + " tools whose head is not their latest";
  }

  const testing::ScopedTempDir tmp_{"tcpcal-store-test-" + TestName()};
  fs::path dir_;
  std::string db_;
  std::string schema_;
};

INSTANTIATE_TEST_SUITE_P(Stores, StoreTest,
                         ::testing::Values(Backend::kSqlite,
                                           Backend::kPostgres),
                         BackendName);

// What only the SQLite store has: its file.
class SqliteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(tmp_.ok()) << tmp_.error();
    dir_ = tmp_.path();
    path_ = (dir_ / "tools.db").string();
  }

  std::unique_ptr<SqliteStore> Open() { return Open(path_); }
  static std::unique_ptr<SqliteStore> Open(const std::string& path) {
    absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(path);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }

  const testing::ScopedTempDir tmp_{"tcpcal-store-test-" + TestName()};
  fs::path dir_;
  std::string path_;
};

v1::ToolRecord Record(const std::string& robot, const std::string& tool,
                      double x, double y, double z,
                      v1::RecordKind kind = v1::RECORD_KIND_CALIBRATION) {
  v1::ToolRecord r;
  r.set_robot(robot);
  r.set_tool(tool);
  r.set_kind(kind);
  r.mutable_tcp()->set_x(x);
  r.mutable_tcp()->set_y(y);
  r.mutable_tcp()->set_z(z);
  return r;
}

// A record with every caller-given field set.
v1::ToolRecord FullRecord() {
  v1::ToolRecord r = Record("r1", "gripper", 1.5, -36.25, 114.5);
  for (double c : {0.01, 0.001, 0.0, 0.001, 0.02, 0.0, 0.0, 0.0, 0.03}) {
    r.add_tcp_covariance(c);
  }
  r.set_method(v1::METHOD_MULTI_APPROACH);
  r.set_pose_count(12);
  r.set_inlier_count(11);
  r.set_rms_residual_mm(0.12);
  r.set_mean_residual_mm(0.1);
  r.set_max_residual_mm(0.31);
  r.set_max_orientation_spread_deg(88.5);
  r.set_note("after crash in cell 4");
  r.set_request_id("req-17");
  r.set_source("four_point.csv");
  return r;
}

std::vector<int64_t> Revisions(const std::vector<v1::ToolRecord>& records) {
  std::vector<int64_t> revisions;
  for (const v1::ToolRecord& r : records) revisions.push_back(r.revision());
  return revisions;
}

std::vector<int64_t> OneTo(int64_t n) {
  std::vector<int64_t> v;
  for (int64_t i = 1; i <= n; ++i) v.push_back(i);
  return v;
}

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// --- Saving -----------------------------------------------------------------

TEST_P(StoreTest, SaveAssignsRevisionTimeAndKeepsEveryField) {
  auto store = Open();
  const v1::ToolRecord in = FullRecord();
  const int64_t before = NowMicros();
  absl::StatusOr<v1::ToolRecord> saved = store->Save(in, DriftLimitValues());
  const int64_t after = NowMicros();
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->revision(), 1);
  EXPECT_GE(saved->saved_at_us(), before);
  EXPECT_LE(saved->saved_at_us(), after);
  ASSERT_TRUE(saved->has_drift());
  EXPECT_FALSE(saved->drift().has_previous());
  EXPECT_EQ(saved->drift().distance_mm(), 0);
  EXPECT_FALSE(saved->drift().exceeds_limit());

  // Apart from what the store assigns, the record is what was given.
  v1::ToolRecord expected = in;
  expected.set_revision(1);
  expected.set_saved_at_us(saved->saved_at_us());
  *expected.mutable_drift() = saved->drift();
  EXPECT_TRUE(MessageDifferencer::Equals(*saved, expected))
      << saved->DebugString();

  absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "gripper");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*got, *saved)) << got->DebugString();
}

TEST_P(StoreTest, SaveIgnoresGivenRevisionTimeAndDrift) {
  auto store = Open();
  v1::ToolRecord in = Record("r1", "t", 0, 0, 100);
  in.set_revision(42);
  in.set_saved_at_us(5);
  in.mutable_drift()->set_has_previous(true);
  in.mutable_drift()->set_distance_mm(9);
  absl::StatusOr<v1::ToolRecord> saved = store->Save(in, DriftLimitValues());
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->revision(), 1);
  EXPECT_GT(saved->saved_at_us(), 5);
  EXPECT_FALSE(saved->drift().has_previous());
  EXPECT_EQ(saved->drift().distance_mm(), 0);
}

TEST_P(StoreTest, UnspecifiedKindIsCad) {
  auto store = Open();
  absl::StatusOr<v1::ToolRecord> saved = store->Save(
      Record("r1", "t", 0, 0, 100, v1::RECORD_KIND_UNSPECIFIED), {});
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->kind(), v1::RECORD_KIND_CAD);
  EXPECT_EQ(store->Get("r1", "t")->kind(), v1::RECORD_KIND_CAD);
}

TEST_P(StoreTest, SaveReportsDriftFromThePreviousRecord) {
  auto store = Open();
  v1::ToolRecord first = Record("r1", "t", 0, 0, 250);
  for (double c : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0004}) {
    first.add_tcp_covariance(c);
  }
  ASSERT_TRUE(store->Save(first, DriftLimitValues()).ok());

  // 0.2 mm along z; variances along z 0.0004 + 0.0005: sigma 0.03 mm.
  v1::ToolRecord second = Record("r1", "t", 0, 0, 250.2);
  for (double c : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0005}) {
    second.add_tcp_covariance(c);
  }
  absl::StatusOr<v1::ToolRecord> s = store->Save(second, {1.0, 10.0});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->revision(), 2);
  const v1::Drift& d = s->drift();
  EXPECT_TRUE(d.has_previous());
  EXPECT_EQ(d.previous_revision(), 1);
  EXPECT_NEAR(d.delta_mm().z(), 0.2, 1e-9);
  EXPECT_NEAR(d.distance_mm(), 0.2, 1e-9);
  EXPECT_NEAR(d.sigmas(), 0.2 / 0.03, 1e-6);
  EXPECT_FALSE(d.exceeds_limit());  // 0.2 mm < 1, 6.7 sigmas < 10
  EXPECT_EQ(d.limit_mm(), 1.0);
  EXPECT_EQ(d.limit_sigmas(), 10.0);

  // A bent tool: 3 mm sideways, no covariance, default limits.
  absl::StatusOr<v1::ToolRecord> bent =
      store->Save(Record("r1", "t", 3, 0, 250.2), DriftLimitValues());
  ASSERT_TRUE(bent.ok()) << bent.status();
  EXPECT_EQ(bent->drift().previous_revision(), 2);
  EXPECT_NEAR(bent->drift().distance_mm(), 3, 1e-9);
  EXPECT_TRUE(bent->drift().exceeds_limit());
  // The drift is stored with the record.
  EXPECT_TRUE(MessageDifferencer::Equals(*store->Get("r1", "t"), *bent));
}

TEST_P(StoreTest, AcknowledgedSaveIsCommittedInTheFile) {
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 1, 2, 3), {}).ok());
  // Another connection sees it at once: the save returned after its COMMIT.
  EXPECT_EQ(Raw("SELECT count(*) FROM tool_records WHERE robot = 'r1' "
                "AND tool = 't' AND revision = 1"),
            "1");
}

TEST_P(StoreTest, SavesSurviveReopen) {
  std::vector<v1::ToolRecord> saved;
  {
    auto store = Open();
    for (int i = 0; i < 3; ++i) {
      absl::StatusOr<v1::ToolRecord> s =
          store->Save(Record("r1", "t", i, 0, 100), DriftLimitValues());
      ASSERT_TRUE(s.ok()) << s.status();
      saved.push_back(*s);
    }
    absl::StatusOr<v1::ToolRecord> other =
        store->Save(FullRecord(), DriftLimitValues());
    ASSERT_TRUE(other.ok());
    saved.push_back(*other);
    ASSERT_TRUE(store->Close().ok());
  }

  auto store = Open();
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "t");
  ASSERT_TRUE(history.ok()) << history.status();
  ASSERT_EQ(history->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(MessageDifferencer::Equals((*history)[i], saved[i]));
  }
  EXPECT_TRUE(
      MessageDifferencer::Equals(*store->Get("r1", "gripper"), saved[3]));
  // Revisions continue after the reopen.
  EXPECT_EQ(store->Save(Record("r1", "t", 9, 0, 100), {})->revision(), 4);
}

TEST_F(SqliteStoreTest, DestructorClosesCleanly) {
  {
    auto store = Open();
    ASSERT_TRUE(store->Save(Record("r1", "t", 1, 2, 3), {}).ok());
    ASSERT_TRUE(store->Get("r1", "t").ok());  // the reader has run too
  }
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("SELECT count(*) FROM tool_records"), "1");
  EXPECT_EQ(raw.Query("PRAGMA journal_mode"), "wal");  // persistent
}

TEST_P(StoreTest, CallsAfterCloseFailCleanly) {
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 1, 2, 3), {}).ok());
  ASSERT_TRUE(store->Close().ok());
  ASSERT_TRUE(store->Close().ok());  // idempotent
  for (const absl::Status& status :
       {store->Save(Record("r1", "t", 1, 2, 3), {}).status(),
        store->Get("r1", "t").status(), store->List("").status(),
        store->History("r1", "t").status(),
        store->Delete("r1", "t", "", "", "").status(),
        store->SaveModel("m", "m", "").status(), store->GetModel("m").status(),
        store->ListModels().status()}) {
    EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
    EXPECT_NE(status.message().find("the store is closed"), std::string::npos)
        << status;
  }
}

// --- History and deletion -------------------------------------------------

TEST_P(StoreTest, HistoryKeepsEveryRecordInOrderWithDeletions) {
  auto store = Open();
  ASSERT_TRUE(store
                  ->Save(Record("r1", "t", 0, 0, 100, v1::RECORD_KIND_CAD),
                         DriftLimitValues())
                  .ok());
  ASSERT_TRUE(store->Save(Record("r1", "t", 0.1, 0, 100), {}).ok());
  absl::StatusOr<v1::ToolRecord> deletion =
      store->Delete("r1", "t", "tool scrapped", "req-9", "");
  ASSERT_TRUE(deletion.ok()) << deletion.status();
  EXPECT_EQ(deletion->revision(), 3);
  EXPECT_EQ(deletion->kind(), v1::RECORD_KIND_DELETION);
  EXPECT_EQ(deletion->note(), "tool scrapped");
  EXPECT_EQ(deletion->request_id(), "req-9");
  EXPECT_FALSE(deletion->has_tcp());
  EXPECT_GT(deletion->saved_at_us(), 0);

  absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "t");
  EXPECT_EQ(got.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(got.status().message(),
            "tool 't' on robot 'r1' was deleted at revision 3");
  EXPECT_TRUE(store->List("r1")->empty());

  // Deleting again: nothing current to delete.
  absl::StatusOr<v1::ToolRecord> again = store->Delete("r1", "t", "", "", "");
  EXPECT_EQ(again.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(again.status().message().find("already deleted at revision 3"),
            std::string::npos)
      << again.status();

  // Saving after a deletion continues the revisions, and the drift is
  // against the last record that was not a deletion (revision 2).
  absl::StatusOr<v1::ToolRecord> revived =
      store->Save(Record("r1", "t", 0.1, 2, 100), {1.0, 0});
  ASSERT_TRUE(revived.ok()) << revived.status();
  EXPECT_EQ(revived->revision(), 4);
  EXPECT_TRUE(revived->drift().has_previous());
  EXPECT_EQ(revived->drift().previous_revision(), 2);
  EXPECT_NEAR(revived->drift().distance_mm(), 2, 1e-9);
  EXPECT_TRUE(revived->drift().exceeds_limit());
  EXPECT_EQ(store->Get("r1", "t")->revision(), 4);

  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "t");
  ASSERT_TRUE(history.ok()) << history.status();
  EXPECT_EQ(Revisions(*history), OneTo(4));
  std::vector<v1::RecordKind> kinds;
  for (const v1::ToolRecord& r : *history) kinds.push_back(r.kind());
  EXPECT_EQ(kinds, (std::vector<v1::RecordKind>{
                       v1::RECORD_KIND_CAD, v1::RECORD_KIND_CALIBRATION,
                       v1::RECORD_KIND_DELETION, v1::RECORD_KIND_CALIBRATION}));
  // saved_at_us never decreases along the history (one clock, in order).
  for (size_t i = 1; i < history->size(); ++i) {
    EXPECT_GE((*history)[i].saved_at_us(), (*history)[i - 1].saved_at_us());
  }
}

TEST_P(StoreTest, UnknownToolsAreNotFoundWithClearMessages) {
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "nope");
  EXPECT_EQ(got.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(got.status().message(), "no tool 'nope' on robot 'r1'");
  EXPECT_EQ(store->Get("r2", "t").status().message(),
            "no tool 't' on robot 'r2'");
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "nope");
  EXPECT_EQ(history.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(history.status().message(), "no tool 'nope' on robot 'r1'");
  absl::StatusOr<v1::ToolRecord> deleted =
      store->Delete("r1", "nope", "", "", "");
  EXPECT_EQ(deleted.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(deleted.status().message(), "no tool 'nope' on robot 'r1'");
  // None of that wrote anything.
  EXPECT_EQ(Revisions(*store->History("r1", "t")), OneTo(1));
}

// --- Listing ----------------------------------------------------------------

TEST_P(StoreTest, ListOrdersByRobotThenToolAndFilters) {
  auto store = Open();
  // Saved out of order; r10 sorts between r1 and r2 (byte-wise).
  const std::vector<std::pair<std::string, std::string>> keys = {
      {"r2", "b"}, {"r1", "z"}, {"r10", "a"},  {"r1", "a"},
      {"r2", "a"}, {"r1", "m"}, {"r1", "gone"}};
  for (const auto& [robot, tool] : keys) {
    ASSERT_TRUE(store->Save(Record(robot, tool, 0, 0, 1), {}).ok());
  }
  // r1/a gets a second revision: List shows the current one.
  ASSERT_TRUE(store->Save(Record("r1", "a", 0, 0, 2), {}).ok());
  ASSERT_TRUE(store->Delete("r1", "gone", "", "", "").ok());

  auto names = [](const std::vector<v1::ToolRecord>& records) {
    std::vector<std::string> out;
    for (const v1::ToolRecord& r : records) {
      out.push_back(r.robot() + "/" + r.tool());
    }
    return out;
  };
  absl::StatusOr<std::vector<v1::ToolRecord>> fleet = store->List("");
  ASSERT_TRUE(fleet.ok()) << fleet.status();
  EXPECT_EQ(names(*fleet), (std::vector<std::string>{"r1/a", "r1/m", "r1/z",
                                                     "r10/a", "r2/a", "r2/b"}));
  EXPECT_EQ((*fleet)[0].revision(), 2);
  EXPECT_EQ((*fleet)[0].tcp().z(), 2);

  absl::StatusOr<std::vector<v1::ToolRecord>> r1 = store->List("r1");
  ASSERT_TRUE(r1.ok()) << r1.status();
  EXPECT_EQ(names(*r1), (std::vector<std::string>{"r1/a", "r1/m", "r1/z"}));
  EXPECT_EQ(names(*store->List("r2")),
            (std::vector<std::string>{"r2/a", "r2/b"}));

  absl::StatusOr<std::vector<v1::ToolRecord>> none = store->List("r3");
  ASSERT_TRUE(none.ok()) << none.status();  // an unknown robot: empty, OK
  EXPECT_TRUE(none->empty());
}

// --- Invalid input ----------------------------------------------------------

TEST_P(StoreTest, InvalidRecordsAreRefusedWithMessages) {
  auto store = Open();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string what;
    v1::ToolRecord record;
    std::string message;
  };
  std::vector<Case> cases;
  cases.push_back({"empty robot", Record("", "t", 0, 0, 1), "robot: empty"});
  cases.push_back({"empty tool", Record("r", "", 0, 0, 1), "tool: empty"});
  cases.push_back({"nan tcp", Record("r", "t", 0, nan, 1), "tcp: not finite"});
  cases.push_back({"inf tcp", Record("r", "t", inf, 0, 1), "tcp: not finite"});
  {
    v1::ToolRecord r = Record("r", "t", 0, 0, 1);
    r.clear_tcp();
    cases.push_back({"no tcp", r, "tcp: missing"});
  }
  {
    v1::ToolRecord r = Record("r", "t", 0, 0, 1);
    for (int i = 0; i < 3; ++i) r.add_tcp_covariance(1);
    cases.push_back({"3 covariance values", r,
                     "tcp_covariance: 3 values, expected 0 or 9"});
  }
  {
    v1::ToolRecord r = Record("r", "t", 0, 0, 1);
    for (int i = 0; i < 9; ++i) r.add_tcp_covariance(i == 4 ? nan : 1);
    cases.push_back({"nan covariance", r, "tcp_covariance[4]: not finite"});
  }
  cases.push_back({"deletion kind",
                   Record("r", "t", 0, 0, 1, v1::RECORD_KIND_DELETION),
                   "kind: RECORD_KIND_DELETION cannot be saved"});
  cases.push_back({"unknown kind",
                   Record("r", "t", 0, 0, 1, static_cast<v1::RecordKind>(42)),
                   "kind: unknown value 42"});
  for (const Case& c : cases) {
    absl::StatusOr<v1::ToolRecord> saved =
        store->Save(c.record, DriftLimitValues());
    EXPECT_EQ(saved.status().code(), absl::StatusCode::kInvalidArgument)
        << c.what;
    EXPECT_NE(saved.status().message().find(c.message), std::string::npos)
        << c.what << ": " << saved.status();
  }
  // Nothing was written.
  EXPECT_TRUE(store->List("")->empty());
  EXPECT_EQ(Raw("SELECT count(*) FROM tool_records"), "0");
}

// --- Concurrency ------------------------------------------------------------

// 8 threads save concurrently to 4 shared tools while 2 more read; every
// save gets its own revision and none is lost.
TEST_P(StoreTest, ConcurrentSavesLoseNothing) {
  constexpr int kThreads = 8;
  constexpr int kSavesPerThread = 40;
  constexpr int kTools = 4;
  auto store = Open();
  std::atomic<int> failures{0};
  std::atomic<bool> writing{true};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kSavesPerThread; ++i) {
        v1::ToolRecord r =
            Record("r1", "tool" + std::to_string(i % kTools), t, i, 100);
        r.set_note(std::to_string(t) + "/" + std::to_string(i));
        absl::StatusOr<v1::ToolRecord> s = store->Save(r, DriftLimitValues());
        if (!s.ok()) {
          ADD_FAILURE() << s.status();
          ++failures;
        }
      }
    });
  }
  std::vector<std::thread> readers;
  for (int t = 0; t < 2; ++t) {
    readers.emplace_back([&] {
      while (writing) {
        absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "tool0");
        if (!got.ok() && got.status().code() != absl::StatusCode::kNotFound) {
          ADD_FAILURE() << got.status();
          ++failures;
        }
        absl::StatusOr<std::vector<v1::ToolRecord>> list = store->List("");
        if (!list.ok() || list->size() > kTools) {
          ADD_FAILURE() << list.status();
          ++failures;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  writing = false;
  for (std::thread& t : readers) t.join();
  ASSERT_EQ(failures, 0);

  constexpr int kPerTool = kThreads * kSavesPerThread / kTools;
  std::set<std::string> notes;
  for (int k = 0; k < kTools; ++k) {
    absl::StatusOr<std::vector<v1::ToolRecord>> history =
        store->History("r1", "tool" + std::to_string(k));
    ASSERT_TRUE(history.ok()) << history.status();
    EXPECT_EQ(Revisions(*history), OneTo(kPerTool));
    for (size_t i = 0; i < history->size(); ++i) {
      const v1::ToolRecord& r = (*history)[i];
      notes.insert(r.note());
      // Each drift is against the revision just before it.
      EXPECT_EQ(r.drift().has_previous(), i > 0);
      EXPECT_EQ(r.drift().previous_revision(), static_cast<int64_t>(i));
    }
  }
  EXPECT_EQ(notes.size(), static_cast<size_t>(kThreads * kSavesPerThread));
  ASSERT_TRUE(store->Close().ok());

  EXPECT_EQ(Intact(), "ok");
  EXPECT_EQ(Raw("SELECT count(*) FROM tool_records"),
            std::to_string(kThreads * kSavesPerThread));
}

// Two stores on one file, as two server processes would be: their write
// transactions wait for each other (busy timeout) and nothing is lost.
TEST_P(StoreTest, TwoStoresOnOneFileLoseNothing) {
  constexpr int kSaves = 60;
  auto a = Open();
  auto b = Open();
  std::atomic<int> failures{0};
  auto run = [&](Store* store, const std::string& who) {
    for (int i = 0; i < kSaves; ++i) {
      v1::ToolRecord r = Record("r1", "shared", i, 0, 100);
      r.set_note(who + std::to_string(i));
      absl::StatusOr<v1::ToolRecord> s = store->Save(r, DriftLimitValues());
      if (!s.ok()) {
        ADD_FAILURE() << s.status();
        ++failures;
      }
      absl::StatusOr<RobotModelEntry> m =
          store->SaveModel("ur10", "model " + who, who);
      if (!m.ok()) {
        ADD_FAILURE() << m.status();
        ++failures;
      }
    }
  };
  std::thread ta(run, a.get(), "a");
  std::thread tb(run, b.get(), "b");
  ta.join();
  tb.join();
  ASSERT_EQ(failures, 0);

  // Each store sees the other's saves.
  for (Store* store : {a.get(), b.get()}) {
    absl::StatusOr<std::vector<v1::ToolRecord>> history =
        store->History("r1", "shared");
    ASSERT_TRUE(history.ok()) << history.status();
    EXPECT_EQ(Revisions(*history), OneTo(2 * kSaves));
    std::set<std::string> notes;
    for (const v1::ToolRecord& r : *history) notes.insert(r.note());
    EXPECT_EQ(notes.size(), 2u * kSaves);
    absl::StatusOr<std::vector<RobotModelEntry>> models =
        store->ModelHistory("ur10");
    ASSERT_TRUE(models.ok()) << models.status();
    ASSERT_EQ(models->size(), 2u * kSaves);
    for (int i = 0; i < 2 * kSaves; ++i) {
      EXPECT_EQ((*models)[i].revision, i + 1);
    }
  }
  ASSERT_TRUE(a->Close().ok());
  ASSERT_TRUE(b->Close().ok());
  EXPECT_EQ(Intact(), "ok");
}

// A process killed (SIGKILL, no close) in the middle of saving: every save
// it acknowledged is in the file afterwards and the file is intact. The
// child reports each acknowledged revision through a pipe after Save
// returned; the parent kills it after a few acknowledgements.
TEST_P(StoreTest, KilledWriterLosesNoAcknowledgedSave) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // child: no gtest assertions here
    close(fds[0]);
    absl::StatusOr<std::unique_ptr<Store>> store = OpenStore(db_);
    if (!store.ok()) _exit(2);
    for (int i = 0; i < 100000; ++i) {
      absl::StatusOr<v1::ToolRecord> s =
          (*store)->Save(Record("r1", "t", i, 0, 1), {});
      if (!s.ok()) _exit(3);
      const int64_t revision = s->revision();
      if (write(fds[1], &revision, sizeof revision) != sizeof revision) {
        _exit(4);
      }
    }
    _exit(5);  // never killed: the parent will notice
  }
  close(fds[1]);
  std::vector<int64_t> acknowledged;
  int64_t revision = 0;
  while (read(fds[0], &revision, sizeof revision) == sizeof revision) {
    acknowledged.push_back(revision);
    if (acknowledged.size() == 25) kill(pid, SIGKILL);
  }
  close(fds[0]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "child status " << status;
  ASSERT_GE(acknowledged.size(), 25u);
  EXPECT_EQ(acknowledged, OneTo(acknowledged.size()));

  EXPECT_EQ(Intact(), "ok");
  auto store = Open();
  ASSERT_TRUE(store != nullptr);
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "t");
  ASSERT_TRUE(history.ok()) << history.status();
  // Every acknowledged save is there; at most one more (committed, killed
  // before it could report).
  ASSERT_GE(history->size(), acknowledged.size());
  EXPECT_LE(history->size(), acknowledged.size() + 1);
  EXPECT_EQ(Revisions(*history), OneTo(history->size()));
  for (size_t i = 0; i < acknowledged.size(); ++i) {
    EXPECT_EQ((*history)[i].tcp().x(), static_cast<double>(i));
  }
}

// Several stores opening one fresh file at the same moment (two servers
// started together): one creates the schema, the others wait, none fails.
TEST_P(StoreTest, ConcurrentOpensOfAFreshFile) {
  constexpr int kStores = 4;
  std::vector<std::unique_ptr<Store>> stores(kStores);
  std::vector<absl::Status> statuses(kStores);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStores; ++i) {
    threads.emplace_back([&, i] {
      absl::StatusOr<std::unique_ptr<Store>> s = OpenStore(db_);
      statuses[i] = s.status();
      if (!s.ok()) return;
      stores[i] = *std::move(s);
      statuses[i] = stores[i]->Save(Record("r1", "t", i, 0, 1), {}).status();
    });
  }
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < kStores; ++i)
    EXPECT_TRUE(statuses[i].ok()) << statuses[i];
  ASSERT_TRUE(stores[0] != nullptr);
  EXPECT_EQ(Revisions(*stores[0]->History("r1", "t")), OneTo(kStores));
}

// --- Opening and migrations -------------------------------------------------

TEST_F(SqliteStoreTest, FreshFileGetsTheLatestSchemaVersion) {
  ASSERT_GE(SqliteStore::LatestSchemaVersion(), 2);
  ASSERT_TRUE(Open() != nullptr);
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("PRAGMA user_version"),
            std::to_string(SqliteStore::LatestSchemaVersion()));
  EXPECT_EQ(raw.Query("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(raw.Query("SELECT count(*) FROM sqlite_schema WHERE type = "
                      "'table' AND name IN ('tool_records', 'robot_models')"),
            "2");
}

TEST_F(SqliteStoreTest, ReopeningIsIdempotent) {
  for (int i = 0; i < 3; ++i) {
    auto store = Open();
    ASSERT_TRUE(store != nullptr);
    absl::StatusOr<v1::ToolRecord> s =
        store->Save(Record("r1", "t", i, 0, 1), {});
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->revision(), i + 1);
  }
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("PRAGMA user_version"),
            std::to_string(SqliteStore::LatestSchemaVersion()));
  EXPECT_EQ(raw.Query("SELECT count(*) FROM sqlite_schema WHERE type = "
                      "'table'"),
            "2");
}

TEST_F(SqliteStoreTest, OlderSchemaIsMigratedKeepingItsData) {
  {
    auto store = Open();
    ASSERT_TRUE(store->Save(FullRecord(), {}).ok());
  }
  {
    // Make the file what version 1 wrote: the tool library only, without
    // the request_id column of version 3.
    RawDb raw(path_);
    raw.Exec(
        "DROP INDEX tool_records_by_request_id; "
        "ALTER TABLE tool_records DROP COLUMN request_id; "
        "DROP TABLE robot_models; PRAGMA user_version = 1;");
  }
  auto store = Open();
  ASSERT_TRUE(store != nullptr);
  EXPECT_EQ(store->Get("r1", "gripper")->note(), "after crash in cell 4");
  // The migration took the record's request id ("req-17") from its proto:
  // the same save again is recognised as a retry.
  absl::StatusOr<v1::ToolRecord> retried = store->Save(FullRecord(), {});
  ASSERT_TRUE(retried.ok()) << retried.status();
  EXPECT_EQ(retried->revision(), 1);
  EXPECT_EQ(Revisions(*store->History("r1", "gripper")), OneTo(1));
  absl::StatusOr<RobotModelEntry> m = store->SaveModel("ur10", "bytes", "");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->revision, 1);
  store.reset();
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("PRAGMA user_version"),
            std::to_string(SqliteStore::LatestSchemaVersion()));
}

TEST_F(SqliteStoreTest, NewerSchemaIsRefused) {
  ASSERT_TRUE(Open() != nullptr);
  const int newer = SqliteStore::LatestSchemaVersion() + 1;
  {
    RawDb raw(path_);
    raw.Exec("PRAGMA user_version = " + std::to_string(newer));
  }
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  const std::string message(store.status().message());
  EXPECT_NE(message.find(path_), std::string::npos) << message;
  EXPECT_NE(message.find("schema version " + std::to_string(newer) +
                         " is newer than this tcpcal supports"),
            std::string::npos)
      << message;
  // Refusing changed nothing.
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("PRAGMA user_version"), std::to_string(newer));
}

TEST_F(SqliteStoreTest, AnotherApplicationsDatabaseIsRefused) {
  {
    RawDb raw(path_);
    raw.Exec("CREATE TABLE customers (name TEXT)");
  }
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("not a tcpcal database"),
            std::string::npos)
      << store.status();
  RawDb raw(path_);
  EXPECT_EQ(raw.Query("SELECT count(*) FROM sqlite_schema"), "1");
}

TEST_F(SqliteStoreTest, AFileThatIsNotADatabaseIsRefused) {
  std::ofstream(path_) << "robot,tool,x,y,z\n" << std::string(4096, 'x');
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(path_);
  ASSERT_FALSE(store.ok());
  const std::string message(store.status().message());
  EXPECT_NE(message.find(path_), std::string::npos) << message;
  EXPECT_NE(message.find("file is not a database"), std::string::npos)
      << message;
}

TEST_F(SqliteStoreTest, CreatesMissingParentDirectoriesOnlyWhenAsked) {
  const std::string nested = (dir_ / "var" / "lib" / "tcpcal.db").string();
  absl::StatusOr<std::unique_ptr<SqliteStore>> refused =
      OpenSqliteStore(nested);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("does not exist"),
            std::string::npos)
      << refused.status();
  EXPECT_FALSE(fs::exists(dir_ / "var"));

  SqliteStoreOptions options;
  options.create_parent_directories = true;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store =
      OpenSqliteStore(nested, options);
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_TRUE((*store)->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  EXPECT_TRUE(fs::is_regular_file(nested));
}

// --db values that name no store: a URI of another scheme, and a path
// through folders that do not exist. Nothing is created.
TEST_F(SqliteStoreTest, OpenStoreRefusesOtherUrisAndCreatesNoFolders) {
  for (const std::string db :
       {std::string("mysql://u@h/db"), std::string("file:tools.db"),
        std::string("sqlite:///tmp/x.db"), std::string("postgresq://h/db")}) {
    absl::StatusOr<std::unique_ptr<Store>> store = OpenStore(db);
    ASSERT_FALSE(store.ok()) << db;
    EXPECT_EQ(store.status().code(), absl::StatusCode::kInvalidArgument) << db;
    EXPECT_NE(store.status().message().find("postgresql://"), std::string::npos)
        << store.status();
  }
  EXPECT_FALSE(LooksLikeUri("var/tcpcal.db"));
  EXPECT_FALSE(LooksLikeUri("/srv/a:b/tools.db"));
  const std::string dotted = (dir_ / "x" / ".." / "y" / "tools.db").string();
  EXPECT_FALSE(OpenStore(dotted).ok());
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  EXPECT_FALSE(fs::exists(dir_ / "y"));
}

// The waits of one call (for the writer connection, then for SQLite's
// lock) share one end: the deadline less the margin taken when it was set,
// however long the first wait took. (Each taking a tenth of what the other
// left made a save overrun its deadline on a busy machine.)
TEST(ScopedStoreDeadline, WaitsInARowEndBeforeTheDeadlinesMargin) {
  using std::chrono::milliseconds;
  EXPECT_EQ(ScopedStoreDeadline::WaitBudget(milliseconds(7)), milliseconds(7));
  const auto deadline = std::chrono::system_clock::now() + milliseconds(2500);
  ScopedStoreDeadline scoped(deadline);  // margin: a tenth, at most 200 ms
  const auto end = deadline - milliseconds(200);
  EXPECT_EQ(ScopedStoreDeadline::WaitBudget(milliseconds(7)), milliseconds(7));
  auto before = std::chrono::system_clock::now();
  milliseconds budget = ScopedStoreDeadline::WaitBudget(milliseconds(60000));
  EXPECT_GT(budget, milliseconds(0));
  EXPECT_LE(before + budget, end);
  // A first wait that used most of it; the second ends at the same point.
  std::this_thread::sleep_for(budget - milliseconds(1000));
  before = std::chrono::system_clock::now();
  budget = ScopedStoreDeadline::WaitBudget(milliseconds(60000));
  EXPECT_LE(before + budget, end);
  {
    ScopedStoreDeadline passed(std::chrono::system_clock::now());
    EXPECT_EQ(ScopedStoreDeadline::WaitBudget(milliseconds(60000)),
              milliseconds(0));
  }
  before = std::chrono::system_clock::now();
  EXPECT_LE(before + ScopedStoreDeadline::WaitBudget(milliseconds(60000)), end);
}

TEST_F(SqliteStoreTest, UnopenablePathsGiveClearErrors) {
  // A directory.
  absl::StatusOr<std::unique_ptr<SqliteStore>> dir =
      OpenSqliteStore(dir_.string());
  ASSERT_FALSE(dir.ok());
  EXPECT_NE(dir.status().message().find(dir_.string()), std::string::npos);
  EXPECT_NE(dir.status().message().find("is a directory"), std::string::npos)
      << dir.status();

  // Under a regular file.
  const std::string file = (dir_ / "plain.txt").string();
  std::ofstream(file) << "x";
  const std::string under = file + "/sub/tools.db";
  SqliteStoreOptions create;
  create.create_parent_directories = true;
  absl::StatusOr<std::unique_ptr<SqliteStore>> bad =
      OpenSqliteStore(under, create);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(under), std::string::npos)
      << bad.status();
  EXPECT_NE(bad.status().message().find("cannot create directory"),
            std::string::npos)
      << bad.status();

  EXPECT_EQ(OpenSqliteStore("").status().code(),
            absl::StatusCode::kInvalidArgument);
}

// A file SQLite cannot create: in a read-only directory, or (as root, who
// ignores permissions) in /proc. The message is SQLite's, with the path.
TEST_F(SqliteStoreTest, UncreatableFileGivesSqlitesMessage) {
  const fs::path ro = dir_ / "ro";
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  const std::string path = geteuid() == 0 ? "/proc/tcpcal_store_test_" +
                                                std::to_string(getpid()) + ".db"
                                          : (ro / "tools.db").string();
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(path);
  fs::permissions(ro, fs::perms::owner_all);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find(path), std::string::npos)
      << store.status();
  EXPECT_NE(store.status().message().find("unable to open database file"),
            std::string::npos)
      << store.status();
}

// --- Robot models -----------------------------------------------------------

TEST_P(StoreTest, RobotModelsKeepHistoryAndDeletions) {
  auto store = Open();
  // Opaque bytes, NULs included, kept exactly.
  const std::string v1_bytes("\x0a\x04ur10\x00\xff\x01", 9);
  const std::string v2_bytes("\x0a\x04ur10\x00\xfe", 8);
  absl::StatusOr<RobotModelEntry> first =
      store->SaveModel("ur10", v1_bytes, "from the vendor");
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->name, "ur10");
  EXPECT_EQ(first->revision, 1);
  EXPECT_GT(first->saved_at_us, 0);
  EXPECT_FALSE(first->deleted);
  absl::StatusOr<RobotModelEntry> second =
      store->SaveModel("ur10", v2_bytes, "calibrated");
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->revision, 2);
  ASSERT_TRUE(store->SaveModel("kr6", "k", "").ok());
  ASSERT_TRUE(store->SaveModel("abb", "a", "").ok());

  absl::StatusOr<RobotModelEntry> got = store->GetModel("ur10");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->revision, 2);
  EXPECT_EQ(got->model, v2_bytes);
  EXPECT_EQ(got->note, "calibrated");
  EXPECT_EQ(got->saved_at_us, second->saved_at_us);

  auto names = [](const std::vector<RobotModelEntry>& entries) {
    std::vector<std::string> out;
    for (const RobotModelEntry& e : entries) out.push_back(e.name);
    return out;
  };
  EXPECT_EQ(names(*store->ListModels()),
            (std::vector<std::string>{"abb", "kr6", "ur10"}));
  EXPECT_EQ(store->ListModels()->back().revision, 2);

  absl::StatusOr<RobotModelEntry> deletion =
      store->DeleteModel("kr6", "retired");
  ASSERT_TRUE(deletion.ok()) << deletion.status();
  EXPECT_TRUE(deletion->deleted);
  EXPECT_EQ(deletion->revision, 2);
  EXPECT_TRUE(deletion->model.empty());
  EXPECT_EQ(store->GetModel("kr6").status().message(),
            "robot model 'kr6' was deleted at revision 2");
  EXPECT_EQ(store->GetModel("kr6").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(names(*store->ListModels()),
            (std::vector<std::string>{"abb", "ur10"}));
  EXPECT_EQ(store->DeleteModel("kr6", "").status().code(),
            absl::StatusCode::kNotFound);

  // Saved again after the deletion: revision 3.
  EXPECT_EQ(store->SaveModel("kr6", "k2", "")->revision, 3);
  absl::StatusOr<std::vector<RobotModelEntry>> history =
      store->ModelHistory("kr6");
  ASSERT_TRUE(history.ok()) << history.status();
  ASSERT_EQ(history->size(), 3u);
  EXPECT_EQ((*history)[0].model, "k");
  EXPECT_TRUE((*history)[1].deleted);
  EXPECT_EQ((*history)[1].note, "retired");
  EXPECT_EQ((*history)[2].model, "k2");

  // Survives a reopen, bytes intact.
  store.reset();
  store = Open();
  absl::StatusOr<std::vector<RobotModelEntry>> ur10 =
      store->ModelHistory("ur10");
  ASSERT_TRUE(ur10.ok()) << ur10.status();
  ASSERT_EQ(ur10->size(), 2u);
  EXPECT_EQ((*ur10)[0].model, v1_bytes);
  EXPECT_EQ((*ur10)[0].note, "from the vendor");
  EXPECT_EQ((*ur10)[1].model, v2_bytes);
}

TEST_P(StoreTest, RobotModelErrors) {
  auto store = Open();
  EXPECT_EQ(store->SaveModel("", "m", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->SaveModel("", "m", "").status().message(), "name: empty");
  EXPECT_EQ(store->SaveModel("ur10", "", "").status().message(),
            "model: empty");
  EXPECT_EQ(store->GetModel("ur10").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(store->GetModel("ur10").status().message(),
            "no robot model 'ur10'");
  EXPECT_EQ(store->ModelHistory("ur10").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteModel("ur10", "").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_TRUE(store->ListModels()->empty());
}

TEST_P(StoreTest, ConcurrentModelSavesLoseNothing) {
  constexpr int kThreads = 4;
  constexpr int kSaves = 25;
  auto store = Open();
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kSaves; ++i) {
        if (!store->SaveModel("ur10", "m", std::to_string(t * kSaves + i))
                 .ok()) {
          ++failures;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, 0);
  absl::StatusOr<std::vector<RobotModelEntry>> history =
      store->ModelHistory("ur10");
  ASSERT_TRUE(history.ok()) << history.status();
  ASSERT_EQ(history->size(), static_cast<size_t>(kThreads * kSaves));
  std::set<std::string> notes;
  for (size_t i = 0; i < history->size(); ++i) {
    EXPECT_EQ((*history)[i].revision, static_cast<int64_t>(i + 1));
    notes.insert((*history)[i].note);
  }
  EXPECT_EQ(notes.size(), static_cast<size_t>(kThreads * kSaves));
}

// The store is usable through its interfaces alone (what the service sees).
TEST_P(StoreTest, WorksThroughTheInterfaces) {
  auto store = Open();
  ToolStore& tools = *store;
  RobotModelStore& models = *store;
  ASSERT_TRUE(tools.Save(Record("r1", "t", 0, 0, 1), {}).ok());
  ASSERT_TRUE(models.SaveModel("ur10", "m", "").ok());
  EXPECT_EQ(tools.List("")->size(), 1u);
  EXPECT_EQ(models.ListModels()->size(), 1u);
}

// --- Idempotent saves (both stores) -----------------------------------------

// Each record after the first drifts from the one just before it (no
// deletions in between): previous_revision and delta_mm say so exactly.
void ExpectDriftChain(const std::vector<v1::ToolRecord>& history) {
  for (size_t i = 0; i < history.size(); ++i) {
    const v1::ToolRecord& r = history[i];
    ASSERT_TRUE(r.has_drift()) << r.DebugString();
    EXPECT_EQ(r.drift().has_previous(), i > 0) << r.DebugString();
    if (i == 0) continue;
    const v1::ToolRecord& p = history[i - 1];
    EXPECT_EQ(r.drift().previous_revision(), p.revision());
    EXPECT_EQ(r.drift().delta_mm().x(), r.tcp().x() - p.tcp().x());
    EXPECT_EQ(r.drift().delta_mm().y(), r.tcp().y() - p.tcp().y());
    EXPECT_EQ(r.drift().delta_mm().z(), r.tcp().z() - p.tcp().z());
  }
}

TEST_P(StoreTest, RetriedSaveReturnsTheFirstRecord) {
  auto store = Open();
  v1::ToolRecord job1 = Record("r1", "t", 0, 0, 100);
  job1.set_request_id("job-1");
  job1.set_note("first");
  absl::StatusOr<v1::ToolRecord> first = store->Save(job1, {});
  ASSERT_TRUE(first.ok()) << first.status();
  v1::ToolRecord job2 = Record("r1", "t", 0.5, 0, 100);
  job2.set_request_id("job-2");
  absl::StatusOr<v1::ToolRecord> second = store->Save(job2, {});
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(second->revision(), 2);

  // job-1 again: the record it made, as stored (its revision, time and
  // drift), and nothing added. The request id decides, not the content.
  v1::ToolRecord retry = job1;
  retry.mutable_tcp()->set_x(7);
  absl::StatusOr<v1::ToolRecord> again = store->Save(retry, {0.1, 0.1});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*again, *first))
      << again->DebugString();
  EXPECT_EQ(Revisions(*store->History("r1", "t")), OneTo(2));
  EXPECT_EQ(store->Get("r1", "t")->revision(), 2);

  // Another store on the database (another server) knows it too.
  auto other = Open();
  absl::StatusOr<v1::ToolRecord> elsewhere = other->Save(job1, {});
  ASSERT_TRUE(elsewhere.ok()) << elsewhere.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*elsewhere, *first));

  // A request id names a save of one tool: another tool may use it.
  v1::ToolRecord u = Record("r1", "u", 0, 0, 100);
  u.set_request_id("job-1");
  EXPECT_EQ(store->Save(u, {})->revision(), 1);
  // Without a request id every save is a new one.
  EXPECT_EQ(store->Save(Record("r1", "t", 0, 0, 100), {})->revision(), 3);
  EXPECT_EQ(store->Save(Record("r1", "t", 0, 0, 100), {})->revision(), 4);
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "t");
  ASSERT_TRUE(history.ok()) << history.status();
  EXPECT_EQ(Revisions(*history), OneTo(4));
  ExpectDriftChain(*history);
}

TEST_P(StoreTest, RetriedDeleteReturnsTheFirstDeletion) {
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  absl::StatusOr<v1::ToolRecord> deleted =
      store->Delete("r1", "t", "scrapped", "del-1", "");
  ASSERT_TRUE(deleted.ok()) << deleted.status();
  absl::StatusOr<v1::ToolRecord> again =
      store->Delete("r1", "t", "scrapped", "del-1", "");
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*again, *deleted))
      << again->DebugString();
  // Another deletion is refused as before.
  absl::StatusOr<v1::ToolRecord> other =
      store->Delete("r1", "t", "", "del-2", "");
  EXPECT_EQ(other.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(other.status().message(),
            "tool 't' on robot 'r1' was already deleted at revision 2");
  EXPECT_EQ(Revisions(*store->History("r1", "t")), OneTo(2));
}

TEST_P(StoreTest, ARequestIdNamesEitherASaveOrADeletion) {
  auto store = Open();
  v1::ToolRecord r = Record("r1", "t", 0, 0, 1);
  r.set_request_id("x");
  ASSERT_TRUE(store->Save(r, {}).ok());
  absl::StatusOr<v1::ToolRecord> d = store->Delete("r1", "t", "", "x", "");
  EXPECT_EQ(d.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(d.status().message(),
            "request id 'x' already made revision 1 of tool 't' on robot "
            "'r1', a save; a deletion needs a request id of its own");
  ASSERT_TRUE(store->Delete("r1", "t", "", "y", "").ok());
  v1::ToolRecord s = Record("r1", "t", 0, 0, 1);
  s.set_request_id("y");
  absl::StatusOr<v1::ToolRecord> saved = store->Save(s, {});
  EXPECT_EQ(saved.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(saved.status().message(),
            "request id 'y' already made revision 2 of tool 't' on robot "
            "'r1', a deletion; a save needs a request id of its own");
  EXPECT_EQ(Revisions(*store->History("r1", "t")), OneTo(2));
}

// Eight threads on two stores send the same ten saves (a retry storm):
// each is stored once, and every attempt gets that one record back.
TEST_P(StoreTest, ConcurrentRetriesOfOneSaveStoreItOnce) {
  constexpr int kThreads = 8;
  constexpr int kSaves = 10;
  auto a = Open();
  auto b = Open();
  std::vector<std::vector<v1::ToolRecord>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Store* store = t % 2 == 0 ? a.get() : b.get();
      for (int i = 0; i < kSaves; ++i) {
        v1::ToolRecord r = Record("r1", "t", i, 0, 100);
        r.set_request_id("save-" + std::to_string(i));
        absl::StatusOr<v1::ToolRecord> s = store->Save(r, {});
        if (!s.ok()) {
          ADD_FAILURE() << s.status();
          return;
        }
        got[t].push_back(*s);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  absl::StatusOr<std::vector<v1::ToolRecord>> history = a->History("r1", "t");
  ASSERT_TRUE(history.ok()) << history.status();
  EXPECT_EQ(Revisions(*history), OneTo(kSaves));
  ExpectDriftChain(*history);
  std::map<std::string, v1::ToolRecord> by_id;
  for (const v1::ToolRecord& r : *history) by_id[r.request_id()] = r;
  ASSERT_EQ(by_id.size(), static_cast<size_t>(kSaves));
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_EQ(got[t].size(), static_cast<size_t>(kSaves));
    for (const v1::ToolRecord& r : got[t]) {
      EXPECT_TRUE(MessageDifferencer::Equals(r, by_id[r.request_id()]))
          << r.DebugString();
    }
  }
}

// Four processes (as four servers are) save one tool at once: revisions
// 1..N without a gap or a duplicate, each acknowledged save present once
// with what that process saved, and the drift chain unbroken.
TEST_P(StoreTest, SeveralProcessesSaveOneToolWithoutGaps) {
  constexpr int kProcesses = 4;
  constexpr int kSaves = 30;
  struct Child {
    pid_t pid = -1;
    int fd = -1;
  };
  std::vector<Child> children;
  for (int p = 0; p < kProcesses; ++p) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {  // child: no gtest assertions here
      close(fds[0]);
      absl::StatusOr<std::unique_ptr<Store>> store = OpenStore(db_);
      if (!store.ok()) _exit(2);
      for (int i = 0; i < kSaves; ++i) {
        v1::ToolRecord r = Record("r1", "shared", p, i, 100);
        r.set_note(std::to_string(p) + "/" + std::to_string(i));
        absl::StatusOr<v1::ToolRecord> s = (*store)->Save(r, {});
        if (!s.ok()) _exit(3);
        const int64_t revision = s->revision();
        if (write(fds[1], &revision, sizeof revision) != sizeof revision) {
          _exit(4);
        }
      }
      _exit(0);
    }
    close(fds[1]);
    children.push_back({pid, fds[0]});
  }
  // note -> the revision its save was acknowledged with.
  std::map<std::string, int64_t> acknowledged;
  for (int p = 0; p < kProcesses; ++p) {
    int64_t revision = 0;
    int i = 0;
    while (read(children[p].fd, &revision, sizeof revision) ==
           sizeof revision) {
      acknowledged[std::to_string(p) + "/" + std::to_string(i++)] = revision;
    }
    close(children[p].fd);
    int status = 0;
    ASSERT_EQ(waitpid(children[p].pid, &status, 0), children[p].pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "process " << p << ": wait status " << status;
  }
  ASSERT_EQ(acknowledged.size(), static_cast<size_t>(kProcesses * kSaves));
  auto store = Open();
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      store->History("r1", "shared");
  ASSERT_TRUE(history.ok()) << history.status();
  EXPECT_EQ(Revisions(*history), OneTo(kProcesses * kSaves));
  ExpectDriftChain(*history);
  for (const auto& [note, revision] : acknowledged) {
    ASSERT_GE(revision, 1);
    ASSERT_LE(revision, static_cast<int64_t>(history->size()));
    EXPECT_EQ((*history)[revision - 1].note(), note);
  }
  EXPECT_EQ(Intact(), "ok");
}

// --- SQLite only ------------------------------------------------------------

TEST_F(SqliteStoreTest, CloseCheckpointsAndRemovesTheWal) {
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 1, 2, 3), {}).ok());
  EXPECT_TRUE(fs::exists(path_ + "-wal"));
  ASSERT_TRUE(store->Close().ok());
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
}

TEST_F(SqliteStoreTest, PingIsOkWhileOpen) {
  auto store = Open();
  EXPECT_TRUE(store->Ping().ok());
  EXPECT_EQ(store->Describe(), "SQLite " + path_);
  ASSERT_TRUE(store->Close().ok());
  EXPECT_EQ(store->Ping().code(), absl::StatusCode::kFailedPrecondition);
}

// --- PostgreSQL only --------------------------------------------------------

// A connection of the test's own, to hold locks behind the store's back.
class PgConnection {
 public:
  explicit PgConnection(const std::string& uri)
      : conn_(PQconnectdb(uri.c_str())) {
    EXPECT_EQ(PQstatus(conn_), CONNECTION_OK) << PQerrorMessage(conn_);
  }
  ~PgConnection() { PQfinish(conn_); }
  // "" or the error.
  std::string Exec(const std::string& sql) {
    PGresult* r = PQexec(conn_, sql.c_str());
    const ExecStatusType status = PQresultStatus(r);
    std::string error;
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      error = PQresultErrorMessage(r);
    }
    PQclear(r);
    return error;
  }

 private:
  PGconn* conn_;
};

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
    ASSERT_TRUE(cluster.ok()) << cluster.error();
    std::string error;
    schema_ = cluster.CreateSchema(TestName(), &error);
    ASSERT_FALSE(schema_.empty()) << error;
    uri_ = cluster.Uri(schema_);
  }

  std::unique_ptr<PostgresStore> Open(
      const PostgresStoreOptions& options = {}) {
    return Open(uri_, options);
  }
  static std::unique_ptr<PostgresStore> Open(
      const std::string& uri, const PostgresStoreOptions& options = {}) {
    absl::StatusOr<std::unique_ptr<PostgresStore>> store =
        OpenPostgresStore(uri, options);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }

  std::string Raw(const std::string& sql) {
    std::string error;
    const std::string value = PostgresEnvironment::Cluster().Query(
        "SET search_path TO " + schema_ + "; " + sql, &error);
    EXPECT_TRUE(error.empty()) << error;
    return value;
  }

  std::string schema_;
  std::string uri_;
};

TEST_F(PostgresStoreTest, FreshSchemaGetsTheLatestVersion) {
  ASSERT_GE(PostgresStore::LatestSchemaVersion(), 1);
  for (int i = 0; i < 2; ++i) {  // the second open changes nothing
    auto store = Open();
    ASSERT_TRUE(store != nullptr);
    EXPECT_EQ(store->Save(Record("r1", "t", i, 0, 1), {})->revision(), i + 1);
    EXPECT_TRUE(store->Ping().ok());
  }
  EXPECT_EQ(Raw("SELECT version FROM tcpcal_schema"),
            std::to_string(PostgresStore::LatestSchemaVersion()));
  EXPECT_EQ(Raw("SELECT count(*) FROM tcpcal_schema"), "1");
  EXPECT_EQ(Raw("SELECT string_agg(table_name, ',' ORDER BY table_name) "
                "FROM information_schema.tables WHERE table_schema = '" +
                schema_ + "'"),
            "robot_model_heads,robot_models,tcpcal_schema,tool_heads,"
            "tool_records");
}

TEST_F(PostgresStoreTest, NewerSchemaIsRefused) {
  ASSERT_TRUE(Open() != nullptr);
  const int newer = PostgresStore::LatestSchemaVersion() + 1;
  Raw("UPDATE tcpcal_schema SET version = " + std::to_string(newer));
  absl::StatusOr<std::unique_ptr<PostgresStore>> store =
      OpenPostgresStore(uri_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(
      store.status().message().find("schema version " + std::to_string(newer) +
                                    " is newer than this tcpcal supports"),
      std::string::npos)
      << store.status();
  EXPECT_EQ(Raw("SELECT version FROM tcpcal_schema"), std::to_string(newer));
}

TEST_F(PostgresStoreTest, AnotherApplicationsTablesAreRefused) {
  // Tables of other names are no business of tcpcal's.
  Raw("CREATE TABLE customers (name TEXT)");
  ASSERT_TRUE(Open() != nullptr);
  // One of tcpcal's names without tcpcal_schema is another application's.
  std::string error;
  const std::string other =
      PostgresEnvironment::Cluster().CreateSchema("other_app", &error);
  ASSERT_FALSE(other.empty()) << error;
  ASSERT_EQ(PostgresEnvironment::Cluster().Exec("CREATE TABLE " + other +
                                                ".tool_records (x INTEGER)"),
            "");
  absl::StatusOr<std::unique_ptr<PostgresStore>> store =
      OpenPostgresStore(PostgresEnvironment::Cluster().Uri(other));
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find("not a tcpcal database"),
            std::string::npos)
      << store.status();
  EXPECT_EQ(
      PostgresEnvironment::Cluster().Query(
          "SELECT to_regclass('" + other + ".tcpcal_schema') IS NULL", &error),
      "t");
}

TEST_F(PostgresStoreTest, UrisAreCheckedAndPasswordsNeverShown) {
  EXPECT_TRUE(IsPostgresUri("postgresql://h/db"));
  EXPECT_TRUE(IsPostgresUri("postgres://h/db"));
  EXPECT_FALSE(IsPostgresUri("var/tcpcal.db"));
  EXPECT_FALSE(IsPostgresUri("postgresql.db"));
  EXPECT_EQ(RedactPostgresUri("postgresql://u:secret@db1:5432/tcpcal"),
            "postgresql://u:***@db1:5432/tcpcal");
  EXPECT_EQ(RedactPostgresUri("postgresql://u@db1/tcpcal?sslmode=require"),
            "postgresql://u@db1/tcpcal?sslmode=require");
  EXPECT_EQ(
      RedactPostgresUri(
          "postgres://db1/tcpcal?user=u&password=secret&sslmode=verify-full"),
      "postgres://db1/tcpcal?user=u&password=***&sslmode=verify-full");
  EXPECT_EQ(RedactPostgresUri("postgresql:///tcpcal?host=/run/pg"),
            "postgresql:///tcpcal?host=/run/pg");

  EXPECT_EQ(OpenPostgresStore("var/tcpcal.db").status().code(),
            absl::StatusCode::kInvalidArgument);
  // Nothing listens there: UNAVAILABLE, naming the database, not its
  // password.
  const std::string nowhere =
      "postgresql://tcpcal:secret@/postgres?host=/nonexistent-tcpcal-dir"
      "&connect_timeout=2";
  absl::StatusOr<std::unique_ptr<PostgresStore>> store =
      OpenPostgresStore(nowhere);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kUnavailable);
  const std::string message(store.status().message());
  EXPECT_NE(message.find("postgresql://tcpcal:***@/postgres"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("cannot connect"), std::string::npos) << message;
  EXPECT_EQ(message.find("secret"), std::string::npos) << message;
}

TEST_F(PostgresStoreTest, NulBytesAreRefusedWithMessages) {
  auto store = Open();
  const std::string nul("a\0b", 3);
  absl::StatusOr<v1::ToolRecord> saved =
      store->Save(Record(nul, "t", 0, 0, 1), {});
  EXPECT_EQ(saved.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(saved.status().message(),
            "robot: contains a NUL byte, which PostgreSQL text cannot hold");
  EXPECT_EQ(store->Get("r", nul).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->SaveModel(nul, "m", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(store->List("")->empty());
}

TEST_F(PostgresStoreTest, ADatabaseThatIsNotUtf8IsRefused) {
  testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
  ASSERT_EQ(cluster.Exec("CREATE DATABASE ascii_db ENCODING 'SQL_ASCII' "
                         "LC_COLLATE 'C' LC_CTYPE 'C' TEMPLATE template0"),
            "");
  std::string uri = cluster.Uri();
  uri.replace(uri.find("/postgres?"), 10, "/ascii_db?");
  absl::StatusOr<std::unique_ptr<PostgresStore>> store = OpenPostgresStore(uri);
  EXPECT_EQ(cluster.Exec("DROP DATABASE ascii_db"), "");
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find(
                "the database's encoding is SQL_ASCII; tcpcal needs UTF8"),
            std::string::npos)
      << store.status();
}

// A tool locked by a stuck transaction: its save gives up with UNAVAILABLE
// at the lock timeout (no hang, no revision used up), reads go on.
TEST_F(PostgresStoreTest, ALockedToolIsUnavailableNotAHang) {
  PostgresStoreOptions options;
  options.lock_timeout = std::chrono::milliseconds(300);
  auto store = Open(options);
  ASSERT_TRUE(store->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  PgConnection holder(uri_);
  ASSERT_EQ(holder.Exec("BEGIN"), "");
  ASSERT_EQ(holder.Exec("SELECT * FROM tool_heads WHERE robot = 'r1' AND "
                        "tool = 't' FOR UPDATE"),
            "");
  absl::StatusOr<v1::ToolRecord> blocked =
      store->Save(Record("r1", "t", 1, 0, 1), {});
  EXPECT_EQ(blocked.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(blocked.status().message().find("lock timeout"), std::string::npos)
      << blocked.status();
  EXPECT_NE(blocked.status().message().find("55P03"), std::string::npos)
      << blocked.status();
  // Reads take no lock.
  EXPECT_EQ(store->Get("r1", "t")->revision(), 1);
  EXPECT_EQ(store->History("r1", "t")->size(), 1u);
  // Other tools are not held up.
  EXPECT_TRUE(store->Save(Record("r1", "u", 0, 0, 1), {}).ok());
  ASSERT_EQ(holder.Exec("ROLLBACK"), "");
  EXPECT_EQ(store->Save(Record("r1", "t", 1, 0, 1), {})->revision(), 2);
}

// The pool opens at most `connections` connections however many threads
// call; a call that finds them all busy past acquire_timeout is
// UNAVAILABLE.
TEST_F(PostgresStoreTest, ThePoolIsBounded) {
  PostgresStoreOptions options;
  options.connections = 2;
  auto store = Open(uri_ + "&application_name=pool_test", options);
  ASSERT_TRUE(store != nullptr);
  std::atomic<bool> saving{true};
  int most = 0;
  std::thread sampler([&] {
    while (saving) {
      std::string error;
      const std::string n = PostgresEnvironment::Cluster().Query(
          "SELECT count(*) FROM pg_stat_activity WHERE application_name = "
          "'pool_test'",
          &error);
      if (error.empty()) most = std::max(most, std::stoi(n));
    }
  });
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 15; ++i) {
        absl::StatusOr<v1::ToolRecord> s =
            store->Save(Record("r1", "t" + std::to_string(t % 3), t, i, 1), {});
        if (!s.ok()) ADD_FAILURE() << s.status();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  saving = false;
  sampler.join();
  EXPECT_GE(most, 1);
  EXPECT_LE(most, 2);
  EXPECT_EQ(Raw("SELECT count(*) FROM tool_records"), "120");

  // One connection, held by a save that waits for a locked tool: a second
  // call waits acquire_timeout for it, then is UNAVAILABLE.
  options.connections = 1;
  options.acquire_timeout = std::chrono::milliseconds(200);
  options.lock_timeout = std::chrono::milliseconds(30000);
  auto single = Open(uri_ + "&application_name=pool_single", options);
  ASSERT_TRUE(single != nullptr);
  PgConnection holder(uri_);
  ASSERT_EQ(holder.Exec("BEGIN"), "");
  ASSERT_EQ(holder.Exec("SELECT * FROM tool_heads WHERE robot = 'r1' AND "
                        "tool = 't0' FOR UPDATE"),
            "");
  std::thread waiting(
      [&] { EXPECT_TRUE(single->Save(Record("r1", "t0", 9, 9, 1), {}).ok()); });
  // Until the save is waiting for the lock (it holds the connection).
  for (int i = 0; i < 2000; ++i) {
    if (Raw("SELECT count(*) FROM pg_stat_activity WHERE application_name "
            "= 'pool_single' AND wait_event_type = 'Lock'") == "1") {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  absl::StatusOr<v1::ToolRecord> busy = single->Get("r1", "t1");
  EXPECT_EQ(busy.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(busy.status().message().find("all 1 connections were busy"),
            std::string::npos)
      << busy.status();
  ASSERT_EQ(holder.Exec("COMMIT"), "");
  waiting.join();
  EXPECT_TRUE(single->Get("r1", "t1").ok());
}

// The database server stops: calls that need it are UNAVAILABLE, and so
// is Ping; when it is back the store carries on by itself (its pooled
// connections died with the server and are replaced).
TEST_F(PostgresStoreTest, TheServerGoingAwayIsUnavailableThenRecovered) {
  testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  ASSERT_TRUE(store->Ping().ok());
  ASSERT_TRUE(cluster.Stop());
  // Whatever happens below, the server is started again for the tests
  // after this one.
  struct Restart {
    testing::PostgresCluster& cluster;
    ~Restart() { cluster.Start(); }
  } restart{cluster};
  EXPECT_EQ(store->Get("r1", "t").status().code(),
            absl::StatusCode::kUnavailable);
  absl::StatusOr<v1::ToolRecord> save =
      store->Save(Record("r1", "t", 1, 0, 1), {});
  EXPECT_EQ(save.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(save.status().message().find("cannot connect"), std::string::npos)
      << save.status();
  EXPECT_EQ(store->Ping().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(store->List("").status().code(), absl::StatusCode::kUnavailable);

  ASSERT_TRUE(cluster.Start()) << cluster.error();
  EXPECT_TRUE(store->Ping().ok());
  absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "t");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->revision(), 1);
  absl::StatusOr<v1::ToolRecord> again =
      store->Save(Record("r1", "t", 1, 0, 1), {});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->revision(), 2);  // the failed save used no revision
}

// A server restart while connections sit in the pool: the first call
// after it meets a dead connection and is carried over to a new one,
// without an error.
TEST_F(PostgresStoreTest, DeadPooledConnectionsAreReplacedWithoutAnError) {
  testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
  auto store = Open();
  ASSERT_TRUE(store->Save(Record("r1", "t", 0, 0, 1), {}).ok());
  ASSERT_TRUE(cluster.Stop());
  ASSERT_TRUE(cluster.Start()) << cluster.error();
  absl::StatusOr<v1::ToolRecord> got = store->Get("r1", "t");
  ASSERT_TRUE(got.ok()) << got.status();
  absl::StatusOr<v1::ToolRecord> saved =
      store->Save(Record("r1", "t", 1, 0, 1), {});
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->revision(), 2);
}

}  // namespace
}  // namespace tcpcal
