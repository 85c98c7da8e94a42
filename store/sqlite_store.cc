#include "store/sqlite_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <unordered_map>
#include <utility>

#include "absl/strings/str_cat.h"
#include "store/drift.h"
#include "store/store_common.h"

namespace tcpcal {
namespace {

using store_internal::AlreadyDeletedModel;
using store_internal::AlreadyDeletedTool;
using store_internal::DeletedModel;
using store_internal::DeletedTool;
using store_internal::NoModel;
using store_internal::NoTool;
using store_internal::NowMicros;
using store_internal::Quoted;
using store_internal::RequestIdTaken;
using store_internal::ValidateRecord;

#define TCPCAL_RETURN_IF_ERROR(expr)     \
  do {                                   \
    const absl::Status status_ = (expr); \
    if (!status_.ok()) return status_;   \
  } while (false)

// 'TCPC' in the database header (PRAGMA application_id), so that another
// application's SQLite file is not mistaken for an empty tool library.
constexpr int kApplicationId = 0x54435043;

// The schema, one entry per version: migrations[i] takes user_version i to
// i + 1. Append only; never edit an entry that has been released.
const char* const kMigrations[] = {
    // 1: the tool library. record is the whole serialized v1::ToolRecord;
    // the other columns are its keys, for lookups and ordering.
    "CREATE TABLE tool_records ("
    "  robot TEXT NOT NULL,"
    "  tool TEXT NOT NULL,"
    "  revision INTEGER NOT NULL CHECK (revision >= 1),"
    "  kind INTEGER NOT NULL,"
    "  saved_at_us INTEGER NOT NULL,"
    "  record BLOB NOT NULL,"
    "  UNIQUE (robot, tool, revision));",
    // 2: the robot-model library (issue 5). model is an opaque serialized
    // v1::RobotModel, empty for a deletion.
    "CREATE TABLE robot_models ("
    "  name TEXT NOT NULL,"
    "  revision INTEGER NOT NULL CHECK (revision >= 1),"
    "  saved_at_us INTEGER NOT NULL,"
    "  deleted INTEGER NOT NULL CHECK (deleted IN (0, 1)),"
    "  model BLOB NOT NULL,"
    "  note TEXT NOT NULL,"
    "  UNIQUE (name, revision));",
    // 3: request ids as a column, so that a retried save finds the record
    // its first attempt made (idempotent saves). Migrate() fills the column
    // of existing records from their serialized proto.
    "ALTER TABLE tool_records ADD COLUMN request_id TEXT NOT NULL DEFAULT '';"
    "CREATE INDEX tool_records_by_request_id ON tool_records "
    "(robot, tool, request_id) WHERE request_id != '';",
};
// The migration after which Migrate() fills tool_records.request_id.
constexpr int kRequestIdVersion = 3;
constexpr int kLatestVersion = sizeof(kMigrations) / sizeof(kMigrations[0]);

static_assert(v1::RECORD_KIND_DELETION == 3, "the SQL below spells it 3");

constexpr char kLatestTool[] =
    "SELECT revision, kind FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "ORDER BY revision DESC LIMIT 1";
constexpr char kLatestToolRecord[] =
    "SELECT record FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "ORDER BY revision DESC LIMIT 1";
constexpr char kLatestLiveToolRecord[] =
    "SELECT record FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "AND kind != 3 ORDER BY revision DESC LIMIT 1";
constexpr char kInsertTool[] =
    "INSERT INTO tool_records (robot, tool, revision, kind, saved_at_us, "
    "record, request_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)";
constexpr char kToolByRequestId[] =
    "SELECT record FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "AND request_id = ?3 AND request_id != '' ORDER BY revision LIMIT 1";
constexpr char kListFleet[] =
    "SELECT r.record FROM tool_records AS r JOIN "
    "(SELECT robot, tool, MAX(revision) AS revision FROM tool_records "
    " GROUP BY robot, tool) AS m USING (robot, tool, revision) "
    "WHERE r.kind != 3 ORDER BY r.robot, r.tool";
constexpr char kListRobot[] =
    "SELECT r.record FROM tool_records AS r JOIN "
    "(SELECT robot, tool, MAX(revision) AS revision FROM tool_records "
    " WHERE robot = ?1 GROUP BY robot, tool) AS m USING (robot, tool, "
    "revision) "
    "WHERE r.kind != 3 ORDER BY r.tool";
// The pages: the same queries from a key on, LIMIT ?3 (one more than the
// page, to know whether another follows). The row value comparison uses the
// (robot, tool, revision) index.
constexpr char kListFleetPage[] =
    "SELECT r.record FROM tool_records AS r JOIN "
    "(SELECT robot, tool, MAX(revision) AS revision FROM tool_records "
    " WHERE (robot, tool) > (?1, ?2) GROUP BY robot, tool) AS m "
    "USING (robot, tool, revision) "
    "WHERE r.kind != 3 ORDER BY r.robot, r.tool LIMIT ?3";
constexpr char kListRobotPage[] =
    "SELECT r.record FROM tool_records AS r JOIN "
    "(SELECT robot, tool, MAX(revision) AS revision FROM tool_records "
    " WHERE robot = ?1 AND tool > ?2 GROUP BY robot, tool) AS m "
    "USING (robot, tool, revision) "
    "WHERE r.kind != 3 ORDER BY r.tool LIMIT ?3";
constexpr char kToolHistoryPage[] =
    "SELECT record FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "AND revision > ?3 ORDER BY revision LIMIT ?4";
constexpr char kToolExists[] =
    "SELECT 1 FROM tool_records WHERE robot = ?1 AND tool = ?2 LIMIT 1";
constexpr char kToolHistory[] =
    "SELECT record FROM tool_records WHERE robot = ?1 AND tool = ?2 "
    "ORDER BY revision";

constexpr char kLatestModel[] =
    "SELECT name, revision, saved_at_us, model, note, deleted FROM "
    "robot_models "
    "WHERE name = ?1 ORDER BY revision DESC LIMIT 1";
constexpr char kInsertModel[] =
    "INSERT INTO robot_models (name, revision, saved_at_us, model, note, "
    "deleted) VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
constexpr char kListModels[] =
    "SELECT r.name, r.revision, r.saved_at_us, r.model, r.note, r.deleted "
    "FROM robot_models AS r JOIN "
    "(SELECT name, MAX(revision) AS revision FROM robot_models GROUP BY name) "
    "AS m USING (name, revision) WHERE r.deleted = 0 ORDER BY r.name";
constexpr char kModelHistory[] =
    "SELECT name, revision, saved_at_us, model, note, deleted FROM "
    "robot_models "
    "WHERE name = ?1 ORDER BY revision";

absl::StatusCode CodeFor(int rc) {
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::StatusCode::kUnavailable;
    case SQLITE_FULL:
      return absl::StatusCode::kResourceExhausted;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::StatusCode::kDataLoss;
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_READONLY:
    case SQLITE_AUTH:
      return absl::StatusCode::kFailedPrecondition;
    default:
      return absl::StatusCode::kInternal;
  }
}

}  // namespace

// One sqlite3 connection, its cached prepared statements and the mutex that
// serializes its users (opened with SQLITE_OPEN_NOMUTEX: the mutex is ours).
class SqliteStore::Connection {
 public:
  static absl::StatusOr<std::unique_ptr<Connection>> Open(
      const std::string& path, int flags, int busy_timeout_ms) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &db,
                                   flags | SQLITE_OPEN_NOMUTEX, nullptr);
    std::unique_ptr<Connection> c(new Connection(path, db));
    if (rc != SQLITE_OK) {
      return absl::Status(
          CodeFor(rc),
          absl::StrCat("cannot open database ", Quoted(path), ": ",
                       db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
    }
    sqlite3_extended_result_codes(db, 1);
    c->busy_timeout_ = std::chrono::milliseconds(busy_timeout_ms);
    sqlite3_busy_handler(db, &Connection::BusyWait, c.get());
    return c;
  }

  ~Connection() { (void)Close(); }

  std::timed_mutex& mu() { return mu_; }

  // The connection's mutex for a write: waits for another thread's write
  // within the busy timeout and the call's deadline (ScopedStoreDeadline),
  // as the busy handler waits for another connection's; not owned when
  // that ran out (then Busy()).
  std::unique_lock<std::timed_mutex> LockForWrite() {
    std::unique_lock<std::timed_mutex> lock(mu_, std::defer_lock);
    if (!lock.try_lock()) {
      (void)lock.try_lock_for(ScopedStoreDeadline::WaitBudget(busy_timeout_));
    }
    return lock;
  }
  absl::Status Busy() const {
    return absl::UnavailableError(absl::StrCat(
        "database ", Quoted(path_),
        ": another save of this server held the writer connection for "
        "the whole wait"));
  }
  sqlite3* db() { return db_; }
  const std::string& path() const { return path_; }

  // An error status naming the path, what was being done and SQLite's
  // message for rc.
  absl::Status Error(int rc, const std::string& what) const {
    const char* message = db_ && sqlite3_errcode(db_) == rc
                              ? sqlite3_errmsg(db_)
                              : sqlite3_errstr(rc);
    return absl::Status(CodeFor(rc), absl::StrCat("database ", Quoted(path_),
                                                  ": ", what, ": ", message));
  }

  absl::Status Exec(const char* sql) {
    char* message = nullptr;
    const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &message);
    if (rc == SQLITE_OK) return absl::OkStatus();
    absl::Status status(
        CodeFor(rc), absl::StrCat("database ", Quoted(path_), ": ", sql, ": ",
                                  message ? message : sqlite3_errstr(rc)));
    sqlite3_free(message);
    return status;
  }

  // The cached statement for sql (a string constant: the cache is keyed by
  // its address), prepared on first use.
  absl::StatusOr<sqlite3_stmt*> Prepare(const char* sql) {
    if (db_ == nullptr) {
      return absl::FailedPreconditionError(
          absl::StrCat("database ", Quoted(path_), ": the store is closed"));
    }
    auto it = statements_.find(sql);
    if (it != statements_.end()) return it->second;
    sqlite3_stmt* stmt = nullptr;
    const int rc = sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT,
                                      &stmt, nullptr);
    if (rc != SQLITE_OK) {
      sqlite3_finalize(stmt);
      return Error(rc, absl::StrCat("preparing ", sql));
    }
    statements_.emplace(sql, stmt);
    return stmt;
  }

  absl::Status Close() {
    if (db_ == nullptr) return absl::OkStatus();
    for (auto& [sql, stmt] : statements_) sqlite3_finalize(stmt);
    statements_.clear();
    const int rc = sqlite3_close(db_);
    if (rc != SQLITE_OK) return Error(rc, "closing");
    db_ = nullptr;
    return absl::OkStatus();
  }

 private:
  Connection(std::string path, sqlite3* db) : path_(std::move(path)), db_(db) {}

  // SQLite's busy handler: waits for another connection's lock, with short
  // sleeps, for up to the busy timeout or what the call's deadline leaves
  // (ScopedStoreDeadline), whichever ends first; then the statement fails
  // SQLITE_BUSY (UNAVAILABLE). sqlite3_busy_timeout would wait out the
  // whole timeout whatever the caller's deadline.
  static int BusyWait(void* self, int count) {
    Connection* c = static_cast<Connection*>(self);
    const auto now = std::chrono::steady_clock::now();
    if (count == 0) {
      c->busy_until_ = now + ScopedStoreDeadline::WaitBudget(c->busy_timeout_);
    }
    if (now >= c->busy_until_) return 0;
    static constexpr int kSleepMs[] = {1, 2, 5, 10, 15, 20, 25, 25, 50};
    const int sleep_ms = kSleepMs[std::min<int>(count, 8)];
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(
        std::chrono::milliseconds(sleep_ms), c->busy_until_ - now));
    return 1;
  }

  const std::string path_;
  sqlite3* db_;
  std::timed_mutex mu_;
  std::unordered_map<const char*, sqlite3_stmt*> statements_;
  std::chrono::milliseconds busy_timeout_{0};
  std::chrono::steady_clock::time_point busy_until_;  // of the current wait
};

namespace {

using Connection = SqliteStore::Connection;

// One use of a cached statement: binds, steps, and on destruction resets it
// and clears its bindings, which also ends the read transaction it held.
class Query {
 public:
  Query(Connection& c, const char* sql) : c_(c), sql_(sql) {
    absl::StatusOr<sqlite3_stmt*> stmt = c.Prepare(sql);
    if (stmt.ok()) {
      stmt_ = *stmt;
    } else {
      status_ = stmt.status();
    }
  }
  ~Query() {
    if (stmt_ != nullptr) {
      sqlite3_reset(stmt_);
      sqlite3_clear_bindings(stmt_);
    }
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  Query& Bind(int i, const std::string& value) {
    Check(stmt_ ? sqlite3_bind_text64(stmt_, i, value.data(), value.size(),
                                      SQLITE_TRANSIENT, SQLITE_UTF8)
                : SQLITE_OK);
    return *this;
  }
  Query& BindBlob(int i, const std::string& value) {
    // A zero-length blob, not NULL: the columns are NOT NULL.
    Check(stmt_
              ? sqlite3_bind_blob64(stmt_, i, value.empty() ? "" : value.data(),
                                    value.size(), SQLITE_TRANSIENT)
              : SQLITE_OK);
    return *this;
  }
  Query& Bind(int i, int64_t value) {
    Check(stmt_ ? sqlite3_bind_int64(stmt_, i, value) : SQLITE_OK);
    return *this;
  }

  // true: a row is ready; false: done.
  absl::StatusOr<bool> Step() {
    if (!status_.ok()) return status_;
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    status_ = c_.Error(rc, sql_);
    return status_;
  }
  absl::Status Run() {  // for statements without rows
    absl::StatusOr<bool> row = Step();
    return row.ok() ? absl::OkStatus() : row.status();
  }

  int64_t Int(int column) { return sqlite3_column_int64(stmt_, column); }
  std::string Text(int column) {
    const void* data = sqlite3_column_blob(stmt_, column);
    const int size = sqlite3_column_bytes(stmt_, column);
    return data ? std::string(static_cast<const char*>(data), size)
                : std::string();
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK && status_.ok()) {
      status_ = c_.Error(rc, absl::StrCat("binding ", sql_));
    }
  }

  Connection& c_;
  const char* sql_;
  sqlite3_stmt* stmt_ = nullptr;
  absl::Status status_;
};

// BEGIN IMMEDIATE on construction (check status()); ROLLBACK on destruction
// unless committed.
class Transaction {
 public:
  explicit Transaction(Connection& c) : c_(c) {
    status_ = Query(c_, "BEGIN IMMEDIATE").Run();
  }
  ~Transaction() {
    if (c_.db() != nullptr && !sqlite3_get_autocommit(c_.db())) {
      (void)Query(c_, "ROLLBACK").Run();
    }
  }
  const absl::Status& status() const { return status_; }
  absl::Status Commit() { return Query(c_, "COMMIT").Run(); }

 private:
  Connection& c_;
  absl::Status status_;
};

absl::StatusOr<v1::ToolRecord> ParseRecord(const std::string& bytes,
                                           const Connection& c) {
  v1::ToolRecord record;
  if (!record.ParseFromString(bytes)) {
    return absl::DataLossError(absl::StrCat("database ", Quoted(c.path()),
                                            ": a tool record does not parse"));
  }
  return record;
}

absl::StatusOr<std::vector<v1::ToolRecord>> Records(Query& q,
                                                    const Connection& c) {
  std::vector<v1::ToolRecord> records;
  while (true) {
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (!*row) return records;
    absl::StatusOr<v1::ToolRecord> record = ParseRecord(q.Text(0), c);
    if (!record.ok()) return record.status();
    records.push_back(*std::move(record));
  }
}

// The tool's record with that request id; nullopt when there is none or the
// id is empty.
absl::StatusOr<std::optional<v1::ToolRecord>> ByRequestId(
    Connection& c, const std::string& robot, const std::string& tool,
    const std::string& request_id) {
  if (request_id.empty()) return std::nullopt;
  Query q(c, kToolByRequestId);
  q.Bind(1, robot).Bind(2, tool).Bind(3, request_id);
  absl::StatusOr<bool> row = q.Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::nullopt;
  absl::StatusOr<v1::ToolRecord> record = ParseRecord(q.Text(0), c);
  if (!record.ok()) return record.status();
  return *std::move(record);
}

// A row of name, revision, saved_at_us, model, note, deleted.
RobotModelEntry ModelEntry(Query& q) {
  RobotModelEntry e;
  e.name = q.Text(0);
  e.revision = q.Int(1);
  e.saved_at_us = q.Int(2);
  e.model = q.Text(3);
  e.note = q.Text(4);
  e.deleted = q.Int(5) != 0;
  return e;
}

// Appends one revision (a deletion when entry.deleted) inside the caller's
// transaction.
absl::Status InsertModel(Connection& c, const RobotModelEntry& entry) {
  Query q(c, kInsertModel);
  q.Bind(1, entry.name)
      .Bind(2, entry.revision)
      .Bind(3, entry.saved_at_us)
      .BindBlob(4, entry.model)
      .Bind(5, entry.note)
      .Bind(6, int64_t{entry.deleted ? 1 : 0});
  return q.Run();
}

absl::StatusOr<std::vector<RobotModelEntry>> ModelEntries(Query& q) {
  std::vector<RobotModelEntry> entries;
  while (true) {
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (!*row) return entries;
    entries.push_back(ModelEntry(q));
  }
}

// The latest revision of the model, a deletion included; nullopt when the
// name has none.
absl::StatusOr<std::optional<RobotModelEntry>> LatestModel(
    Connection& c, const std::string& name) {
  Query q(c, kLatestModel);
  q.Bind(1, name);
  absl::StatusOr<bool> row = q.Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::nullopt;
  return ModelEntry(q);
}

// Puts the database in WAL mode (a setting kept in the file). The switch
// takes an exclusive lock, and when several connections open the same fresh
// file at once SQLite refuses it with SQLITE_BUSY without waiting (the busy
// handler is skipped to avoid a deadlock), so it is retried here, with a
// growing pause, until the busy timeout.
absl::Status UseWal(Connection& c, int busy_timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(busy_timeout_ms);
  std::chrono::milliseconds pause(1);
  while (true) {
    Query q(c, "PRAGMA journal_mode = WAL");
    absl::StatusOr<bool> row = q.Step();
    if (row.ok()) {
      const std::string mode = *row ? q.Text(0) : "";
      if (mode == "wal") return absl::OkStatus();
      return absl::FailedPreconditionError(
          absl::StrCat("database ", Quoted(c.path()),
                       ": cannot use WAL journal mode (got '", mode, "')"));
    }
    if (!absl::IsUnavailable(row.status()) ||
        std::chrono::steady_clock::now() + pause > deadline) {
      return row.status();
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(2 * pause, std::chrono::milliseconds(50));
  }
}

// Copies each record's request id from its serialized proto into the
// request_id column (migration kRequestIdVersion), inside Migrate's
// transaction.
absl::Status FillRequestIds(Connection& c) {
  std::vector<std::pair<int64_t, std::string>> ids;
  {
    Query q(c, "SELECT rowid, record FROM tool_records");
    while (true) {
      absl::StatusOr<bool> row = q.Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      absl::StatusOr<v1::ToolRecord> record = ParseRecord(q.Text(1), c);
      if (!record.ok()) return record.status();
      if (!record->request_id().empty()) {
        ids.emplace_back(q.Int(0), record->request_id());
      }
    }
  }
  for (const auto& [rowid, id] : ids) {
    Query q(c, "UPDATE tool_records SET request_id = ?1 WHERE rowid = ?2");
    q.Bind(1, id).Bind(2, rowid);
    TCPCAL_RETURN_IF_ERROR(q.Run());
  }
  return absl::OkStatus();
}

// Applies the missing migrations in one transaction. Run on the writer
// connection before anything else uses the database.
absl::Status Migrate(Connection& c) {
  TCPCAL_RETURN_IF_ERROR(c.Exec("BEGIN IMMEDIATE"));
  auto fail = [&c](absl::Status status) {
    (void)c.Exec("ROLLBACK");
    return status;
  };
  auto pragma = [&c](const char* sql) -> absl::StatusOr<int64_t> {
    Query q(c, sql);
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    return *row ? q.Int(0) : 0;
  };
  absl::StatusOr<int64_t> version = pragma("PRAGMA user_version");
  if (!version.ok()) return fail(version.status());
  absl::StatusOr<int64_t> app = pragma("PRAGMA application_id");
  if (!app.ok()) return fail(app.status());
  absl::StatusOr<int64_t> objects = pragma(
      "SELECT count(*) FROM sqlite_schema WHERE name NOT LIKE 'sqlite_%'");
  if (!objects.ok()) return fail(objects.status());

  const std::string where = absl::StrCat("database ", Quoted(c.path()), ": ");
  if (*app != 0 && *app != kApplicationId) {
    return fail(absl::FailedPreconditionError(absl::StrCat(
        where, "not a tcpcal database (application_id ", *app, ")")));
  }
  if (*app == 0 && (*version != 0 || *objects != 0)) {
    return fail(absl::FailedPreconditionError(
        absl::StrCat(where, "not a tcpcal database (it holds ", *objects,
                     " tables or indexes of another application)")));
  }
  if (*version > kLatestVersion) {
    return fail(absl::FailedPreconditionError(
        absl::StrCat(where, "schema version ", *version,
                     " is newer than this tcpcal supports (", kLatestVersion,
                     "); it was written by a newer tcpcal, use that one")));
  }
  if (*version == kLatestVersion) return c.Exec("COMMIT");
  for (int64_t v = *version; v < kLatestVersion; ++v) {
    absl::Status status = c.Exec(kMigrations[v]);
    if (status.ok() && v + 1 == kRequestIdVersion) status = FillRequestIds(c);
    if (!status.ok()) {
      return fail(absl::Status(
          status.code(), absl::StrCat("migration to schema version ", v + 1,
                                      ": ", status.message())));
    }
  }
  absl::Status status =
      c.Exec(absl::StrCat("PRAGMA user_version = ", kLatestVersion, ";",
                          "PRAGMA application_id = ", kApplicationId)
                 .c_str());
  if (!status.ok()) return fail(status);
  return c.Exec("COMMIT");
}

}  // namespace

int SqliteStore::LatestSchemaVersion() { return kLatestVersion; }

SqliteStore::SqliteStore(std::string path, std::unique_ptr<Connection> writer,
                         std::unique_ptr<Connection> reader)
    : path_(std::move(path)),
      writer_(std::move(writer)),
      reader_(std::move(reader)) {}

SqliteStore::~SqliteStore() { (void)Close(); }

absl::Status SqliteStore::Close() {
  // The Connection objects stay, closed, so that a call after Close fails
  // with FAILED_PRECONDITION instead of touching freed memory.
  absl::Status status;
  if (reader_) status.Update(reader_->Close());
  if (writer_->db() != nullptr) {
    // Copy what the WAL holds into the database without waiting for other
    // connections; the last connection to close also removes the WAL.
    sqlite3_wal_checkpoint_v2(writer_->db(), nullptr, SQLITE_CHECKPOINT_PASSIVE,
                              nullptr, nullptr);
  }
  status.Update(writer_->Close());
  return status;
}

absl::Status SqliteStore::Ping() {
  // The file is local: it answers whenever the store is open.
  if (writer_->db() == nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("database ", Quoted(path_), ": the store is closed"));
  }
  return absl::OkStatus();
}

std::string SqliteStore::Describe() const {
  return absl::StrCat("SQLite ", path_);
}

absl::StatusOr<v1::ToolRecord> SqliteStore::Save(
    const v1::ToolRecord& record, const DriftLimitValues& limit) {
  TCPCAL_RETURN_IF_ERROR(ValidateRecord(record));
  v1::ToolRecord out = record;
  if (out.kind() == v1::RECORD_KIND_UNSPECIFIED) {
    out.set_kind(v1::RECORD_KIND_CAD);
  }
  out.clear_drift();

  Connection& c = *writer_;
  std::unique_lock<std::timed_mutex> lock = c.LockForWrite();
  if (!lock.owns_lock()) return c.Busy();
  Transaction txn(c);
  TCPCAL_RETURN_IF_ERROR(txn.status());

  // A retried save: the record its first attempt made. BEGIN IMMEDIATE
  // holds the write lock, so no other save can come between this check and
  // the insert.
  absl::StatusOr<std::optional<v1::ToolRecord>> first =
      ByRequestId(c, out.robot(), out.tool(), out.request_id());
  if (!first.ok()) return first.status();
  if (*first) {
    if ((*first)->kind() == v1::RECORD_KIND_DELETION) {
      return RequestIdTaken(**first, /*for_deletion=*/false);
    }
    return **std::move(first);
  }

  int64_t previous_revision = 0;
  {
    Query q(c, kLatestTool);
    q.Bind(1, out.robot()).Bind(2, out.tool());
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (*row) previous_revision = q.Int(0);
  }
  out.set_revision(previous_revision + 1);
  out.set_saved_at_us(NowMicros());
  {
    Query q(c, kLatestLiveToolRecord);
    q.Bind(1, out.robot()).Bind(2, out.tool());
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (*row) {
      absl::StatusOr<v1::ToolRecord> previous = ParseRecord(q.Text(0), c);
      if (!previous.ok()) return previous.status();
      *out.mutable_drift() = ComputeDrift(*previous, out, limit);
    } else {
      out.mutable_drift()->set_has_previous(false);  // present, all zero
    }
  }
  {
    Query q(c, kInsertTool);
    q.Bind(1, out.robot())
        .Bind(2, out.tool())
        .Bind(3, out.revision())
        .Bind(4, static_cast<int64_t>(out.kind()))
        .Bind(5, out.saved_at_us())
        .BindBlob(6, out.SerializeAsString())
        .Bind(7, out.request_id());
    TCPCAL_RETURN_IF_ERROR(q.Run());
  }
  TCPCAL_RETURN_IF_ERROR(txn.Commit());
  return out;
}

absl::StatusOr<v1::ToolRecord> SqliteStore::Get(const std::string& robot,
                                                const std::string& tool) {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  Query q(c, kLatestToolRecord);
  q.Bind(1, robot).Bind(2, tool);
  absl::StatusOr<bool> row = q.Step();
  if (!row.ok()) return row.status();
  if (!*row) return NoTool(robot, tool);
  absl::StatusOr<v1::ToolRecord> record = ParseRecord(q.Text(0), c);
  if (!record.ok()) return record.status();
  if (record->kind() == v1::RECORD_KIND_DELETION) {
    return DeletedTool(robot, tool, record->revision());
  }
  return record;
}

absl::StatusOr<std::vector<v1::ToolRecord>> SqliteStore::List(
    const std::string& robot) {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  if (robot.empty()) {
    Query q(c, kListFleet);
    return Records(q, c);
  }
  Query q(c, kListRobot);
  q.Bind(1, robot);
  return Records(q, c);
}

absl::StatusOr<std::vector<v1::ToolRecord>> SqliteStore::History(
    const std::string& robot, const std::string& tool) {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  Query q(c, kToolHistory);
  q.Bind(1, robot).Bind(2, tool);
  absl::StatusOr<std::vector<v1::ToolRecord>> records = Records(q, c);
  if (records.ok() && records->empty()) return NoTool(robot, tool);
  return records;
}

absl::StatusOr<ToolPage> SqliteStore::ListPage(const std::string& robot,
                                               const std::string& after_robot,
                                               const std::string& after_tool,
                                               int limit) {
  if (limit < 1) return absl::InvalidArgumentError("page size: below 1");
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  absl::StatusOr<std::vector<v1::ToolRecord>> records;
  if (robot.empty()) {
    Query q(c, kListFleetPage);
    q.Bind(1, after_robot).Bind(2, after_tool).Bind(3, int64_t{limit} + 1);
    records = Records(q, c);
  } else {
    Query q(c, kListRobotPage);
    q.Bind(1, robot).Bind(2, after_tool).Bind(3, int64_t{limit} + 1);
    records = Records(q, c);
  }
  if (!records.ok()) return records.status();
  ToolPage page;
  page.more = static_cast<int>(records->size()) > limit;
  if (page.more) records->resize(limit);
  page.records = *std::move(records);
  return page;
}

absl::StatusOr<ToolPage> SqliteStore::HistoryPage(const std::string& robot,
                                                  const std::string& tool,
                                                  int64_t after_revision,
                                                  int limit) {
  if (limit < 1) return absl::InvalidArgumentError("page size: below 1");
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  absl::StatusOr<std::vector<v1::ToolRecord>> records;
  {
    Query q(c, kToolHistoryPage);
    q.Bind(1, robot)
        .Bind(2, tool)
        .Bind(3, after_revision)
        .Bind(4, int64_t{limit} + 1);
    records = Records(q, c);
  }
  if (!records.ok()) return records.status();
  if (records->empty()) {
    Query q(c, kToolExists);
    q.Bind(1, robot).Bind(2, tool);
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (!*row) return NoTool(robot, tool);
  }
  ToolPage page;
  page.more = static_cast<int>(records->size()) > limit;
  if (page.more) records->resize(limit);
  page.records = *std::move(records);
  return page;
}

absl::StatusOr<v1::ToolRecord> SqliteStore::Delete(
    const std::string& robot, const std::string& tool, const std::string& note,
    const std::string& request_id, const std::string& saved_by) {
  Connection& c = *writer_;
  std::unique_lock<std::timed_mutex> lock = c.LockForWrite();
  if (!lock.owns_lock()) return c.Busy();
  Transaction txn(c);
  TCPCAL_RETURN_IF_ERROR(txn.status());
  absl::StatusOr<std::optional<v1::ToolRecord>> first =
      ByRequestId(c, robot, tool, request_id);
  if (!first.ok()) return first.status();
  if (*first) {
    if ((*first)->kind() != v1::RECORD_KIND_DELETION) {
      return RequestIdTaken(**first, /*for_deletion=*/true);
    }
    return **std::move(first);
  }
  int64_t revision = 0;
  {
    Query q(c, kLatestTool);
    q.Bind(1, robot).Bind(2, tool);
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (!*row) return NoTool(robot, tool);
    revision = q.Int(0);
    if (q.Int(1) == v1::RECORD_KIND_DELETION) {
      return AlreadyDeletedTool(robot, tool, revision);
    }
  }
  v1::ToolRecord out;
  out.set_robot(robot);
  out.set_tool(tool);
  out.set_revision(revision + 1);
  out.set_kind(v1::RECORD_KIND_DELETION);
  out.set_saved_at_us(NowMicros());
  out.set_note(note);
  out.set_request_id(request_id);
  out.set_saved_by(saved_by);
  {
    Query q(c, kInsertTool);
    q.Bind(1, robot)
        .Bind(2, tool)
        .Bind(3, out.revision())
        .Bind(4, static_cast<int64_t>(out.kind()))
        .Bind(5, out.saved_at_us())
        .BindBlob(6, out.SerializeAsString())
        .Bind(7, out.request_id());
    TCPCAL_RETURN_IF_ERROR(q.Run());
  }
  TCPCAL_RETURN_IF_ERROR(txn.Commit());
  return out;
}

absl::StatusOr<RobotModelEntry> SqliteStore::SaveModel(
    const std::string& name, const std::string& model,
    const std::string& note) {
  if (name.empty()) return absl::InvalidArgumentError("name: empty");
  if (model.empty()) return absl::InvalidArgumentError("model: empty");
  Connection& c = *writer_;
  std::unique_lock<std::timed_mutex> lock = c.LockForWrite();
  if (!lock.owns_lock()) return c.Busy();
  Transaction txn(c);
  TCPCAL_RETURN_IF_ERROR(txn.status());
  absl::StatusOr<std::optional<RobotModelEntry>> latest = LatestModel(c, name);
  if (!latest.ok()) return latest.status();
  RobotModelEntry e;
  e.revision = *latest ? (*latest)->revision + 1 : 1;
  e.name = name;
  e.saved_at_us = NowMicros();
  e.model = model;
  e.note = note;
  TCPCAL_RETURN_IF_ERROR(InsertModel(c, e));
  TCPCAL_RETURN_IF_ERROR(txn.Commit());
  return e;
}

absl::StatusOr<RobotModelEntry> SqliteStore::GetModel(const std::string& name) {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  absl::StatusOr<std::optional<RobotModelEntry>> latest = LatestModel(c, name);
  if (!latest.ok()) return latest.status();
  if (!*latest) return NoModel(name);
  RobotModelEntry e = **std::move(latest);
  if (e.deleted) return DeletedModel(name, e.revision);
  return e;
}

absl::StatusOr<std::vector<RobotModelEntry>> SqliteStore::ListModels() {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  Query q(c, kListModels);
  return ModelEntries(q);
}

absl::StatusOr<std::vector<RobotModelEntry>> SqliteStore::ModelHistory(
    const std::string& name) {
  Connection& c = reader();
  std::lock_guard<std::timed_mutex> lock(c.mu());
  Query q(c, kModelHistory);
  q.Bind(1, name);
  absl::StatusOr<std::vector<RobotModelEntry>> entries = ModelEntries(q);
  if (entries.ok() && entries->empty()) return NoModel(name);
  return entries;
}

absl::StatusOr<RobotModelEntry> SqliteStore::DeleteModel(
    const std::string& name, const std::string& note) {
  Connection& c = *writer_;
  std::unique_lock<std::timed_mutex> lock = c.LockForWrite();
  if (!lock.owns_lock()) return c.Busy();
  Transaction txn(c);
  TCPCAL_RETURN_IF_ERROR(txn.status());
  absl::StatusOr<std::optional<RobotModelEntry>> latest = LatestModel(c, name);
  if (!latest.ok()) return latest.status();
  if (!*latest) return NoModel(name);
  if ((*latest)->deleted) {
    return AlreadyDeletedModel(name, (*latest)->revision);
  }
  RobotModelEntry e;
  e.revision = (*latest)->revision + 1;
  e.name = name;
  e.saved_at_us = NowMicros();
  e.note = note;
  e.deleted = true;
  TCPCAL_RETURN_IF_ERROR(InsertModel(c, e));
  TCPCAL_RETURN_IF_ERROR(txn.Commit());
  return e;
}

absl::StatusOr<std::unique_ptr<SqliteStore>> OpenSqliteStore(
    const std::string& path) {
  return OpenSqliteStore(path, SqliteStoreOptions());
}

absl::StatusOr<std::unique_ptr<SqliteStore>> OpenSqliteStore(
    const std::string& path, const SqliteStoreOptions& options) {
  namespace fs = std::filesystem;
  if (path.empty()) {
    return absl::InvalidArgumentError("database path: empty");
  }
  // Connections are opened with SQLITE_OPEN_NOMUTEX and guarded by our own
  // mutexes, which needs a library built for multi-threaded use.
  if (sqlite3_threadsafe() == 0) {
    return absl::FailedPreconditionError(
        "the SQLite library was built without thread support "
        "(SQLITE_THREADSAFE=0)");
  }
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && options.create_parent_directories) {
    fs::create_directories(parent, ec);
    if (ec) {
      return absl::FailedPreconditionError(
          absl::StrCat("database ", Quoted(path), ": cannot create directory ",
                       Quoted(parent.string()), ": ", ec.message()));
    }
  } else if (!parent.empty() && !fs::is_directory(parent, ec)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database ", Quoted(path), ": folder ", Quoted(parent.string()),
        " does not exist (tcpcal-server creates only its default var/; "
        "create it, or name a file in a folder that exists)"));
  }
  if (fs::is_directory(path, ec)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database ", Quoted(path), ": is a directory, expected a file"));
  }

  absl::StatusOr<std::unique_ptr<Connection>> writer =
      Connection::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                       options.busy_timeout_ms);
  if (!writer.ok()) return writer.status();
  Connection& w = **writer;
  TCPCAL_RETURN_IF_ERROR(UseWal(w, options.busy_timeout_ms));
  TCPCAL_RETURN_IF_ERROR(w.Exec("PRAGMA synchronous = FULL"));
  TCPCAL_RETURN_IF_ERROR(Migrate(w));

  std::unique_ptr<Connection> reader;
  if (options.reader_connection) {
    absl::StatusOr<std::unique_ptr<Connection>> r =
        Connection::Open(path, SQLITE_OPEN_READWRITE, options.busy_timeout_ms);
    if (!r.ok()) return r.status();
    TCPCAL_RETURN_IF_ERROR((*r)->Exec("PRAGMA query_only = ON"));
    reader = *std::move(r);
  }
  return std::unique_ptr<SqliteStore>(
      new SqliteStore(path, *std::move(writer), std::move(reader)));
}

}  // namespace tcpcal
