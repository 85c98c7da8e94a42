#include "store/postgres_store.h"

#include <endian.h>
#include <libpq-fe.h>

#include <condition_variable>
#include <cstring>
#include <functional>
#include <iterator>
#include <mutex>
#include <optional>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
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
using store_internal::RequestIdTaken;
using store_internal::ValidateRecord;

#define TCPCAL_PG_RETURN_IF_ERROR(expr)  \
  do {                                   \
    const absl::Status status_ = (expr); \
    if (!status_.ok()) return status_;   \
  } while (false)

#define TCPCAL_PG_CONCAT_INNER(a, b) a##b
#define TCPCAL_PG_CONCAT(a, b) TCPCAL_PG_CONCAT_INNER(a, b)
#define TCPCAL_PG_ASSIGN_OR_RETURN(lhs, expr)            \
  auto TCPCAL_PG_CONCAT(result_, __LINE__) = (expr);     \
  if (!TCPCAL_PG_CONCAT(result_, __LINE__).ok()) {       \
    return TCPCAL_PG_CONCAT(result_, __LINE__).status(); \
  }                                                      \
  lhs = *std::move(TCPCAL_PG_CONCAT(result_, __LINE__))

// Type OIDs of the parameters. pg_type.h comes with the server's headers,
// not with libpq-dev; these values are fixed in PostgreSQL's catalog.
constexpr Oid kBoolOid = 16;
constexpr Oid kByteaOid = 17;
constexpr Oid kInt8Oid = 20;
constexpr Oid kInt4Oid = 23;
constexpr Oid kTextOid = 25;

// The advisory lock that serialises the migrations of concurrent opens
// ('TCPC').
constexpr int64_t kMigrationLock = 0x54435043;

// The schema, one list of statements per version: kMigrations[i] takes
// tcpcal_schema.version i to i + 1. Append only; never edit a released one.
//
// tool_heads holds each tool's latest revision: the row a save or a
// deletion locks (see postgres_store.h). record is the whole serialized
// v1::ToolRecord; the other columns are its keys. COLLATE "C": byte-wise
// order, as SQLite's, whatever the database's locale.
constexpr const char* kSchema1[] = {
    "CREATE TABLE tool_heads ("
    "  robot TEXT COLLATE \"C\" NOT NULL,"
    "  tool TEXT COLLATE \"C\" NOT NULL,"
    "  revision BIGINT NOT NULL CHECK (revision >= 1),"
    "  saved_at_us BIGINT NOT NULL,"
    "  PRIMARY KEY (robot, tool))",
    "CREATE TABLE tool_records ("
    "  robot TEXT COLLATE \"C\" NOT NULL,"
    "  tool TEXT COLLATE \"C\" NOT NULL,"
    "  revision BIGINT NOT NULL CHECK (revision >= 1),"
    "  kind INTEGER NOT NULL,"
    "  saved_at_us BIGINT NOT NULL,"
    "  request_id TEXT COLLATE \"C\" NOT NULL,"
    "  record BYTEA NOT NULL,"
    "  PRIMARY KEY (robot, tool, revision),"
    "  FOREIGN KEY (robot, tool) REFERENCES tool_heads (robot, tool))",
    "CREATE UNIQUE INDEX tool_records_by_request_id ON tool_records "
    "(robot, tool, request_id) WHERE request_id <> ''",
    "CREATE TABLE robot_model_heads ("
    "  name TEXT COLLATE \"C\" PRIMARY KEY,"
    "  revision BIGINT NOT NULL CHECK (revision >= 1),"
    "  saved_at_us BIGINT NOT NULL)",
    "CREATE TABLE robot_models ("
    "  name TEXT COLLATE \"C\" NOT NULL REFERENCES robot_model_heads (name),"
    "  revision BIGINT NOT NULL CHECK (revision >= 1),"
    "  saved_at_us BIGINT NOT NULL,"
    "  deleted BOOLEAN NOT NULL,"
    "  model BYTEA NOT NULL,"
    "  note TEXT NOT NULL,"
    "  PRIMARY KEY (name, revision))",
};

struct Migration {
  const char* const* begin;
  const char* const* end;
};
constexpr Migration kMigrations[] = {
    {std::begin(kSchema1), std::end(kSchema1)},
};
constexpr int kLatestVersion = sizeof(kMigrations) / sizeof(kMigrations[0]);

static_assert(v1::RECORD_KIND_DELETION == 3, "the SQL below spells it 3");

constexpr char kTablesPresent[] =
    "SELECT to_regclass('tcpcal_schema') IS NOT NULL, "
    "to_regclass('tool_heads') IS NOT NULL OR "
    "to_regclass('tool_records') IS NOT NULL OR "
    "to_regclass('robot_model_heads') IS NOT NULL OR "
    "to_regclass('robot_models') IS NOT NULL";
constexpr char kCreateSchemaTable[] =
    "CREATE TABLE tcpcal_schema (version INTEGER NOT NULL)";
constexpr char kInitSchemaRow[] =
    "INSERT INTO tcpcal_schema (version) VALUES (0)";
constexpr char kSchemaVersion[] = "SELECT version FROM tcpcal_schema";
constexpr char kSetSchemaVersion[] = "UPDATE tcpcal_schema SET version = $1";

// The database server's clock, in microseconds since the epoch.
#define TCPCAL_PG_NOW_US \
  "(extract(epoch FROM clock_timestamp()) * 1000000)::int8"

// Creates or locks the tool's head row and takes the next revision, in one
// statement; the lock is held until the transaction ends.
constexpr char kLockToolHead[] =
    "INSERT INTO tool_heads AS h (robot, tool, revision, saved_at_us) "
    "VALUES ($1, $2, 1, " TCPCAL_PG_NOW_US
    ") "
    "ON CONFLICT (robot, tool) DO UPDATE SET revision = h.revision + 1, "
    "saved_at_us = GREATEST(EXCLUDED.saved_at_us, h.saved_at_us) "
    "RETURNING revision, saved_at_us";
// Locks an existing tool's head row; its latest record's revision and kind.
constexpr char kToolHeadForUpdate[] =
    "SELECT h.revision, r.kind FROM tool_heads AS h JOIN tool_records AS r "
    "ON r.robot = h.robot AND r.tool = h.tool AND r.revision = h.revision "
    "WHERE h.robot = $1 AND h.tool = $2 FOR UPDATE OF h";
constexpr char kBumpToolHead[] =
    "UPDATE tool_heads SET revision = revision + 1, "
    "saved_at_us = GREATEST(" TCPCAL_PG_NOW_US
    ", saved_at_us) "
    "WHERE robot = $1 AND tool = $2 RETURNING revision, saved_at_us";
constexpr char kToolByRequestId[] =
    "SELECT record FROM tool_records WHERE robot = $1 AND tool = $2 "
    "AND request_id = $3";
// In one round trip: the record a first attempt of this save stored (its
// request id, $3, when not empty), flagged, and the latest record that is
// not a deletion (the one the drift is against). A statement of its own,
// after the lock: at READ COMMITTED it then sees every save committed
// before the lock was granted (a read in the locking statement would not).
constexpr char kFirstAttemptAndPrevious[] =
    "SELECT record, ($3 <> '' AND request_id = $3) FROM tool_records "
    "WHERE robot = $1 AND tool = $2 AND (($3 <> '' AND request_id = $3) OR "
    "revision = (SELECT max(revision) FROM tool_records "
    "WHERE robot = $1 AND tool = $2 AND kind <> 3))";
constexpr char kInsertTool[] =
    "INSERT INTO tool_records (robot, tool, revision, kind, saved_at_us, "
    "request_id, record) VALUES ($1, $2, $3, $4, $5, $6, $7)";
constexpr char kLatestToolRecord[] =
    "SELECT record FROM tool_records WHERE robot = $1 AND tool = $2 "
    "ORDER BY revision DESC LIMIT 1";
constexpr char kListFleet[] =
    "SELECT r.record FROM tool_heads AS h JOIN tool_records AS r "
    "ON r.robot = h.robot AND r.tool = h.tool AND r.revision = h.revision "
    "WHERE r.kind <> 3 ORDER BY h.robot, h.tool";
constexpr char kListRobot[] =
    "SELECT r.record FROM tool_heads AS h JOIN tool_records AS r "
    "ON r.robot = h.robot AND r.tool = h.tool AND r.revision = h.revision "
    "WHERE h.robot = $1 AND r.kind <> 3 ORDER BY h.tool";
constexpr char kToolHistory[] =
    "SELECT record FROM tool_records WHERE robot = $1 AND tool = $2 "
    "ORDER BY revision";
// The pages: from a key on, LIMIT one more than the page (to know whether
// another follows).
constexpr char kListFleetPage[] =
    "SELECT r.record FROM tool_heads AS h JOIN tool_records AS r "
    "ON r.robot = h.robot AND r.tool = h.tool AND r.revision = h.revision "
    "WHERE (h.robot, h.tool) > ($1, $2) AND r.kind <> 3 "
    "ORDER BY h.robot, h.tool LIMIT $3";
constexpr char kListRobotPage[] =
    "SELECT r.record FROM tool_heads AS h JOIN tool_records AS r "
    "ON r.robot = h.robot AND r.tool = h.tool AND r.revision = h.revision "
    "WHERE h.robot = $1 AND h.tool > $2 AND r.kind <> 3 "
    "ORDER BY h.tool LIMIT $3";
constexpr char kToolHistoryPage[] =
    "SELECT record FROM tool_records WHERE robot = $1 AND tool = $2 "
    "AND revision > $3 ORDER BY revision LIMIT $4";
constexpr char kToolHeadExists[] =
    "SELECT 1 FROM tool_heads WHERE robot = $1 AND tool = $2";

constexpr char kLockModelHead[] =
    "INSERT INTO robot_model_heads AS h (name, revision, saved_at_us) "
    "VALUES ($1, 1, " TCPCAL_PG_NOW_US
    ") "
    "ON CONFLICT (name) DO UPDATE SET revision = h.revision + 1, "
    "saved_at_us = GREATEST(EXCLUDED.saved_at_us, h.saved_at_us) "
    "RETURNING revision, saved_at_us";
constexpr char kModelHeadForUpdate[] =
    "SELECT m.revision, m.deleted FROM robot_model_heads AS h "
    "JOIN robot_models AS m ON m.name = h.name AND m.revision = h.revision "
    "WHERE h.name = $1 FOR UPDATE OF h";
constexpr char kBumpModelHead[] =
    "UPDATE robot_model_heads SET revision = revision + 1, "
    "saved_at_us = GREATEST(" TCPCAL_PG_NOW_US
    ", saved_at_us) "
    "WHERE name = $1 RETURNING revision, saved_at_us";
constexpr char kInsertModel[] =
    "INSERT INTO robot_models (name, revision, saved_at_us, deleted, model, "
    "note) VALUES ($1, $2, $3, $4, $5, $6)";
constexpr char kLatestModel[] =
    "SELECT name, revision, saved_at_us, model, note, deleted "
    "FROM robot_models WHERE name = $1 ORDER BY revision DESC LIMIT 1";
constexpr char kListModels[] =
    "SELECT m.name, m.revision, m.saved_at_us, m.model, m.note, m.deleted "
    "FROM robot_model_heads AS h JOIN robot_models AS m "
    "ON m.name = h.name AND m.revision = h.revision "
    "WHERE NOT m.deleted ORDER BY h.name";
constexpr char kModelHistory[] =
    "SELECT name, revision, saved_at_us, model, note, deleted "
    "FROM robot_models WHERE name = $1 ORDER BY revision";

#undef TCPCAL_PG_NOW_US

// The parameters of one statement, all sent in binary form (text as its
// UTF-8 bytes, integers big-endian), so nothing is ever spliced into SQL.
class Params {
 public:
  Params& Text(const std::string& value) { return Add(kTextOid, value); }
  Params& Bytes(const std::string& value) { return Add(kByteaOid, value); }
  Params& Int8(int64_t value) {
    const uint64_t big = htobe64(static_cast<uint64_t>(value));
    return Add(kInt8Oid, std::string(reinterpret_cast<const char*>(&big), 8));
  }
  Params& Int4(int32_t value) {
    const uint32_t big = htobe32(static_cast<uint32_t>(value));
    return Add(kInt4Oid, std::string(reinterpret_cast<const char*>(&big), 4));
  }
  Params& Bool(bool value) { return Add(kBoolOid, std::string(1, value)); }

  int size() const { return static_cast<int>(values_.size()); }
  const std::vector<std::string>& values() const { return values_; }
  const std::vector<Oid>& types() const { return types_; }

 private:
  Params& Add(Oid type, std::string value) {
    types_.push_back(type);
    values_.push_back(std::move(value));
    return *this;
  }

  std::vector<std::string> values_;
  std::vector<Oid> types_;
};

// A statement's rows, in binary form.
class Result {
 public:
  explicit Result(PGresult* result) : result_(result, &PQclear) {}

  int rows() const { return PQntuples(result_.get()); }
  bool Null(int row, int column) const {
    return PQgetisnull(result_.get(), row, column) != 0;
  }
  std::string Bytes(int row, int column) const {
    return std::string(PQgetvalue(result_.get(), row, column),
                       PQgetlength(result_.get(), row, column));
  }
  // An int2, int4 or int8 column.
  int64_t Int(int row, int column) const {
    const char* value = PQgetvalue(result_.get(), row, column);
    switch (PQgetlength(result_.get(), row, column)) {
      case 8: {
        uint64_t big;
        std::memcpy(&big, value, 8);
        return static_cast<int64_t>(be64toh(big));
      }
      case 4: {
        uint32_t big;
        std::memcpy(&big, value, 4);
        return static_cast<int32_t>(be32toh(big));
      }
      case 2: {
        uint16_t big;
        std::memcpy(&big, value, 2);
        return static_cast<int16_t>(be16toh(big));
      }
      default:
        return 0;
    }
  }
  bool Bool(int row, int column) const {
    return PQgetlength(result_.get(), row, column) == 1 &&
           PQgetvalue(result_.get(), row, column)[0] != 0;
  }

 private:
  std::unique_ptr<PGresult, void (*)(PGresult*)> result_;
};

// libpq's messages end with a newline and may span lines ("...failed: No
// such file or directory\n\tIs the server running locally...").
std::string OneLine(const char* message) {
  std::string out;
  bool blank = false;
  for (const char* p = message ? message : ""; *p; ++p) {
    if (*p == '\n' || *p == '\t' || *p == ' ') {
      blank = true;
      continue;
    }
    if (blank && !out.empty()) out += ' ';
    blank = false;
    out += *p;
  }
  return out;
}

// The code for a server error's SQLSTATE. Anything that a later attempt may
// not meet (the connection, the server restarting or read-only during a
// failover, a lock or statement timeout, too many connections) is
// UNAVAILABLE.
absl::StatusCode CodeFor(const std::string& state) {
  if (state.size() != 5) return absl::StatusCode::kInternal;
  const std::string cls = state.substr(0, 2);
  if (cls == "08" || state == "57P01" || state == "57P02" || state == "57P03" ||
      state == "55P03" || state == "57014" || state == "25P03" ||
      state == "25006" || state == "53300" || state == "53200") {
    return absl::StatusCode::kUnavailable;
  }
  if (state == "53100") return absl::StatusCode::kResourceExhausted;
  if (cls == "40") return absl::StatusCode::kAborted;
  if (cls == "22") return absl::StatusCode::kInvalidArgument;
  if (state == "42501" || cls == "28") {
    return absl::StatusCode::kPermissionDenied;
  }
  if (state == "XX001" || state == "XX002") return absl::StatusCode::kDataLoss;
  if (cls == "3D" || cls == "42") return absl::StatusCode::kFailedPrecondition;
  return absl::StatusCode::kInternal;
}

// A NUL byte cannot be stored in a text column.
absl::Status CheckText(const char* field, const std::string& value) {
  if (value.find('\0') == std::string::npos) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field,
                   ": contains a NUL byte, which PostgreSQL text "
                   "cannot hold"));
}

std::string SetTimeout(std::chrono::milliseconds ms) {
  return absl::StrCat(ms.count(), "ms");
}

}  // namespace

bool IsPostgresUri(const std::string& db) {
  return absl::StartsWith(db, "postgresql://") ||
         absl::StartsWith(db, "postgres://");
}

std::string RedactPostgresUri(const std::string& uri) {
  std::string out = uri;
  const size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const size_t start = scheme + 3;
    size_t end = out.find_first_of("/?", start);
    if (end == std::string::npos) end = out.size();
    const size_t at = out.rfind('@', end == 0 ? 0 : end - 1);
    if (at != std::string::npos && at >= start) {
      const size_t colon = out.find(':', start);
      if (colon != std::string::npos && colon < at) {
        out.replace(colon + 1, at - colon - 1, "***");
      }
    }
  }
  const size_t query = out.find('?');
  if (query == std::string::npos) return out;
  std::vector<std::string> params = absl::StrSplit(out.substr(query + 1), '&');
  for (std::string& p : params) {
    if (absl::StartsWith(p, "password=")) p = "password=***";
  }
  return absl::StrCat(out.substr(0, query + 1), absl::StrJoin(params, "&"));
}

// One libpq connection. Used by one thread at a time (a pool lease).
class PostgresStore::Connection {
 public:
  struct Settings {
    int connect_timeout_s = 5;
    std::chrono::milliseconds statement_timeout{30000};
    std::chrono::milliseconds lock_timeout{10000};
    std::chrono::milliseconds idle_in_transaction_timeout{30000};
  };

  static absl::StatusOr<std::unique_ptr<Connection>> Open(
      const std::string& uri, const std::string& described,
      const Settings& settings) {
    // Keywords are processed in order, the last value of each winning: the
    // defaults before the URI (dbname, expanded), client_encoding after it.
    // The keepalives and tcp_user_timeout notice a server that vanished
    // (no FIN, no RST) within about 20 s instead of the kernel's hours.
    const std::string connect_timeout =
        std::to_string(settings.connect_timeout_s);
    const char* keywords[] = {"connect_timeout",     "application_name",
                              "keepalives",          "keepalives_idle",
                              "keepalives_interval", "keepalives_count",
                              "tcp_user_timeout",    "dbname",
                              "client_encoding",     nullptr};
    const char* values[] = {connect_timeout.c_str(),
                            "tcpcal-server",
                            "1",
                            "10",
                            "3",
                            "3",
                            "15000",
                            uri.c_str(),
                            "UTF8",
                            nullptr};
    PGconn* conn = PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
    if (conn == nullptr) {
      return absl::ResourceExhaustedError(
          absl::StrCat("database ", described, ": libpq is out of memory"));
    }
    std::unique_ptr<Connection> c(new Connection(conn, described));
    if (PQstatus(conn) != CONNECTION_OK) {
      return absl::UnavailableError(
          absl::StrCat("database ", described,
                       ": cannot connect: ", OneLine(PQerrorMessage(conn))));
    }
    absl::StatusOr<Result> set = c->Exec(
        "SELECT set_config('statement_timeout', $1, false), "
        "set_config('lock_timeout', $2, false), "
        "set_config('idle_in_transaction_session_timeout', $3, false)",
        Params()
            .Text(SetTimeout(settings.statement_timeout))
            .Text(SetTimeout(settings.lock_timeout))
            .Text(SetTimeout(settings.idle_in_transaction_timeout)));
    if (!set.ok()) return set.status();
    return c;
  }

  ~Connection() { PQfinish(conn_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  PGconn* get() { return conn_; }
  const std::string& described() const { return described_; }

  // The connection broke, or the server ended the session: it is of no
  // further use.
  bool Broken() const { return lost_ || PQstatus(conn_) != CONNECTION_OK; }
  bool InTransaction() const {
    return PQtransactionStatus(conn_) != PQTRANS_IDLE;
  }

  // Runs one statement; its rows, or an error naming the database and
  // giving the server's message and SQLSTATE.
  absl::StatusOr<Result> Exec(const char* sql,
                              const Params& params = Params()) {
    const Arrays a(params);
    return Check(PQexecParams(conn_, sql, params.size(), params.types().data(),
                              a.values.data(), a.lengths.data(),
                              a.formats.data(), /*resultFormat=*/1));
  }

  // Runs the statements as Exec does, sent together in one round trip
  // (libpq's pipeline mode); each one's result. After a failure the
  // server skips the rest (their status says so) up to the end of the
  // batch; a transaction that was open is then in error, to be rolled
  // back.
  struct Statement {
    const char* sql;
    Params params;
  };
  std::vector<absl::StatusOr<Result>> ExecTogether(
      const std::vector<Statement>& statements) {
    std::vector<absl::StatusOr<Result>> results;
    if (PQenterPipelineMode(conn_) != 1) {
      while (results.size() < statements.size()) {
        results.push_back(Check(nullptr));
      }
      return results;
    }
    size_t sent = 0;
    for (const Statement& s : statements) {
      const Arrays a(s.params);
      if (PQsendQueryParams(conn_, s.sql, s.params.size(),
                            s.params.types().data(), a.values.data(),
                            a.lengths.data(), a.formats.data(),
                            /*resultFormat=*/1) != 1) {
        break;
      }
      ++sent;
    }
    if (PQpipelineSync(conn_) != 1) sent = 0;
    bool broken = sent < statements.size();
    for (size_t i = 0; i < sent && !broken; ++i) {
      PGresult* raw = PQgetResult(conn_);
      if (raw == nullptr) {
        broken = true;
        break;
      }
      // The end of this statement's results.
      while (PGresult* extra = PQgetResult(conn_)) PQclear(extra);
      if (PQresultStatus(raw) == PGRES_PIPELINE_ABORTED) {
        PQclear(raw);
        results.push_back(absl::AbortedError(absl::StrCat(
            "database ", described_,
            ": not run, an earlier statement of its batch failed")));
        continue;
      }
      results.push_back(Check(raw));
    }
    if (!broken) {
      PGresult* sync = PQgetResult(conn_);
      broken = sync == nullptr || PQresultStatus(sync) != PGRES_PIPELINE_SYNC;
      PQclear(sync);
    }
    if (broken || PQexitPipelineMode(conn_) != 1) {
      // The connection's state is unknown: it is not used again.
      lost_ = true;
      while (results.size() < statements.size()) {
        results.push_back(absl::UnavailableError(absl::StrCat(
            "database ", described_, ": ", OneLine(PQerrorMessage(conn_)),
            " (the connection broke during a batch)")));
      }
    }
    return results;
  }

 private:
  Connection(PGconn* conn, std::string described)
      : conn_(conn), described_(std::move(described)) {}

  // The pointer arrays libpq takes, over params' own storage.
  struct Arrays {
    explicit Arrays(const Params& params) : formats(params.size(), 1) {
      for (const std::string& v : params.values()) {
        values.push_back(v.data());
        lengths.push_back(static_cast<int>(v.size()));
      }
    }
    std::vector<const char*> values;
    std::vector<int> lengths;
    std::vector<int> formats;
  };

  // The rows of a statement's result (taking it), or an error naming the
  // database with the server's message and SQLSTATE.
  absl::StatusOr<Result> Check(PGresult* raw) {
    Result result(raw);
    const ExecStatusType status = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
    if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) {
      return result;
    }
    const char* state =
        raw ? PQresultErrorField(raw, PG_DIAG_SQLSTATE) : nullptr;
    std::string message = raw ? OneLine(PQresultErrorMessage(raw)) : "";
    if (message.empty()) message = OneLine(PQerrorMessage(conn_));
    absl::StatusCode code =
        state ? CodeFor(state) : absl::StatusCode::kUnavailable;
    if (PQstatus(conn_) != CONNECTION_OK ||
        (state &&
         (absl::StartsWith(state, "08") || absl::StartsWith(state, "57P")))) {
      lost_ = true;
      code = absl::StatusCode::kUnavailable;
    }
    return absl::Status(
        code, absl::StrCat("database ", described_, ": ", message,
                           state ? absl::StrCat(" (SQLSTATE ", state, ")")
                                 : std::string()));
  }

  PGconn* const conn_;
  const std::string described_;
  bool lost_ = false;
};

// The bounded pool of connections, and Ping's own connection.
class PostgresStore::Pool {
 public:
  Pool(std::string uri, std::string described,
       const PostgresStoreOptions& options)
      : uri_(std::move(uri)),
        described_(std::move(described)),
        size_(std::max(1, options.connections)),
        acquire_timeout_(options.acquire_timeout) {
    settings_.connect_timeout_s = options.connect_timeout_s;
    settings_.statement_timeout = options.statement_timeout;
    settings_.lock_timeout = options.lock_timeout;
    settings_.idle_in_transaction_timeout = options.idle_in_transaction_timeout;
    ping_settings_ = settings_;
    ping_settings_.connect_timeout_s = options.ping_connect_timeout_s;
    ping_settings_.statement_timeout = options.ping_timeout;
  }

  // A free connection, else a new one while fewer than size exist, else
  // one freed within the acquire timeout. *fresh: it was opened for this
  // call.
  absl::StatusOr<std::unique_ptr<Connection>> Acquire(bool* fresh) {
    std::unique_lock<std::mutex> lock(mu_);
    // Within the call's deadline (ScopedStoreDeadline) when it has one.
    const std::chrono::milliseconds wait =
        ScopedStoreDeadline::WaitBudget(acquire_timeout_);
    const auto deadline = std::chrono::steady_clock::now() + wait;
    while (true) {
      if (closed_) return Closed();
      if (!idle_.empty()) {
        std::unique_ptr<Connection> c = std::move(idle_.back());
        idle_.pop_back();
        *fresh = false;
        return c;
      }
      if (open_ < size_) {
        ++open_;
        lock.unlock();
        absl::StatusOr<std::unique_ptr<Connection>> c =
            Connection::Open(uri_, described_, settings_);
        if (!c.ok()) {
          lock.lock();
          --open_;
          available_.notify_one();
          return c.status();
        }
        *fresh = true;
        return c;
      }
      if (available_.wait_until(lock, deadline) == std::cv_status::timeout &&
          idle_.empty() && open_ >= size_ && !closed_) {
        return absl::UnavailableError(absl::StrCat(
            "database ", described_, ": all ", size_,
            " connections were busy for ", wait.count(), " ms; retry later"));
      }
    }
  }

  // Takes a connection back; a broken one, or one left in a transaction, is
  // closed instead.
  void Release(std::unique_ptr<Connection> c) {
    std::unique_lock<std::mutex> lock(mu_);
    if (closed_ || c->Broken() || c->InTransaction()) {
      --open_;
      lock.unlock();
      c.reset();
      available_.notify_one();
      return;
    }
    idle_.push_back(std::move(c));
    lock.unlock();
    available_.notify_one();
  }

  // Closes the idle connections: after one was found dead (the server
  // restarted), the others are too.
  void DropIdle() {
    std::vector<std::unique_ptr<Connection>> dropped;
    {
      std::lock_guard<std::mutex> lock(mu_);
      dropped.swap(idle_);
      open_ -= static_cast<int>(dropped.size());
    }
    available_.notify_all();
  }

  absl::Status Ping() {
    std::unique_lock<std::mutex> lock(ping_mu_, std::try_to_lock);
    // A ping already under way (a health check that overlaps another).
    if (!lock.owns_lock()) return absl::OkStatus();
    {
      std::lock_guard<std::mutex> pool_lock(mu_);
      if (closed_) return Closed();
    }
    if (ping_ && ping_->Broken()) ping_.reset();
    if (!ping_) {
      absl::StatusOr<std::unique_ptr<Connection>> c =
          Connection::Open(uri_, described_, ping_settings_);
      if (!c.ok()) return absl::UnavailableError(c.status().message());
      ping_ = *std::move(c);
    }
    absl::StatusOr<Result> r = ping_->Exec("SELECT 1");
    if (!r.ok()) {
      ping_.reset();
      return absl::UnavailableError(r.status().message());
    }
    return absl::OkStatus();
  }

  // Idempotent. Connections in use are closed when they come back.
  void Close() {
    std::vector<std::unique_ptr<Connection>> dropped;
    {
      std::lock_guard<std::mutex> lock(mu_);
      closed_ = true;
      dropped.swap(idle_);
      open_ -= static_cast<int>(dropped.size());
    }
    available_.notify_all();
    std::lock_guard<std::mutex> lock(ping_mu_);
    ping_.reset();
  }

  absl::Status Closed() const {
    return absl::FailedPreconditionError(
        absl::StrCat("database ", described_, ": the store is closed"));
  }

 private:
  const std::string uri_;
  const std::string described_;
  const int size_;
  const std::chrono::milliseconds acquire_timeout_;
  Connection::Settings settings_;
  Connection::Settings ping_settings_;

  std::mutex mu_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<Connection>> idle_;
  int open_ = 0;  // idle or leased
  bool closed_ = false;

  std::mutex ping_mu_;
  std::unique_ptr<Connection> ping_;
};

namespace {

using Connection = PostgresStore::Connection;

// BEGIN on construction (check status()); ROLLBACK on destruction unless
// committed.
class Transaction {
 public:
  explicit Transaction(Connection& c) : c_(c) {
    status_ = c_.Exec(kBegin).status();
  }
  // BEGIN and the transaction's first statement in one round trip;
  // *first: that statement's result.
  Transaction(Connection& c, const char* sql, Params params,
              absl::StatusOr<Result>* first)
      : c_(c) {
    std::vector<absl::StatusOr<Result>> results =
        c_.ExecTogether({{kBegin, Params()}, {sql, std::move(params)}});
    status_ = results[0].status();
    *first = std::move(results[1]);
  }
  // Rolls back whatever is still open (also a transaction in error).
  ~Transaction() {
    if (!c_.Broken() && c_.InTransaction()) (void)c_.Exec("ROLLBACK");
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  const absl::Status& status() const { return status_; }
  absl::Status Commit() { return c_.Exec("COMMIT").status(); }
  // The transaction's last statement and COMMIT in one round trip: the
  // first error, or OK once committed.
  absl::Status CommitAfter(const char* sql, Params params) {
    std::vector<absl::StatusOr<Result>> results =
        c_.ExecTogether({{sql, std::move(params)}, {"COMMIT", Params()}});
    if (!results[0].ok()) return results[0].status();
    return results[1].status();
  }

 private:
  static constexpr char kBegin[] = "BEGIN ISOLATION LEVEL READ COMMITTED";
  Connection& c_;
  absl::Status status_;
};

absl::StatusOr<v1::ToolRecord> ParseRecord(const std::string& bytes,
                                           const Connection& c) {
  v1::ToolRecord record;
  if (!record.ParseFromString(bytes)) {
    return absl::DataLossError(absl::StrCat("database ", c.described(),
                                            ": a tool record does not parse"));
  }
  return record;
}

absl::StatusOr<std::vector<v1::ToolRecord>> Records(const Result& r,
                                                    const Connection& c) {
  std::vector<v1::ToolRecord> records;
  records.reserve(r.rows());
  for (int i = 0; i < r.rows(); ++i) {
    absl::StatusOr<v1::ToolRecord> record = ParseRecord(r.Bytes(i, 0), c);
    if (!record.ok()) return record.status();
    records.push_back(*std::move(record));
  }
  return records;
}

// The tool's record with that request id; nullopt when none or the id is
// empty.
absl::StatusOr<std::optional<v1::ToolRecord>> ByRequestId(
    Connection& c, const std::string& robot, const std::string& tool,
    const std::string& request_id) {
  if (request_id.empty()) return std::nullopt;
  TCPCAL_PG_ASSIGN_OR_RETURN(
      Result r, c.Exec(kToolByRequestId,
                       Params().Text(robot).Text(tool).Text(request_id)));
  if (r.rows() == 0) return std::nullopt;
  return ParseRecord(r.Bytes(0, 0), c);
}

// A row of name, revision, saved_at_us, model, note, deleted.
RobotModelEntry ModelEntry(const Result& r, int row) {
  RobotModelEntry e;
  e.name = r.Bytes(row, 0);
  e.revision = r.Int(row, 1);
  e.saved_at_us = r.Int(row, 2);
  e.model = r.Bytes(row, 3);
  e.note = r.Bytes(row, 4);
  e.deleted = r.Bool(row, 5);
  return e;
}

std::vector<RobotModelEntry> ModelEntries(const Result& r) {
  std::vector<RobotModelEntry> entries;
  entries.reserve(r.rows());
  for (int i = 0; i < r.rows(); ++i) entries.push_back(ModelEntry(r, i));
  return entries;
}

absl::Status InsertModel(Connection& c, const RobotModelEntry& e) {
  return c
      .Exec(kInsertModel, Params()
                              .Text(e.name)
                              .Int8(e.revision)
                              .Int8(e.saved_at_us)
                              .Bool(e.deleted)
                              .Bytes(e.model)
                              .Text(e.note))
      .status();
}

// kInsertTool's parameters.
Params InsertToolParams(const v1::ToolRecord& r) {
  return Params()
      .Text(r.robot())
      .Text(r.tool())
      .Int8(r.revision())
      .Int4(r.kind())
      .Int8(r.saved_at_us())
      .Text(r.request_id())
      .Bytes(r.SerializeAsString());
}

// Applies the missing migrations in one transaction, under an advisory
// lock that makes concurrent opens take turns.
absl::Status Migrate(Connection& c) {
  Transaction txn(c);
  TCPCAL_PG_RETURN_IF_ERROR(txn.status());
  TCPCAL_PG_RETURN_IF_ERROR(
      c.Exec("SELECT pg_advisory_xact_lock($1)", Params().Int8(kMigrationLock))
          .status());
  const std::string where = absl::StrCat("database ", c.described(), ": ");
  TCPCAL_PG_ASSIGN_OR_RETURN(Result present, c.Exec(kTablesPresent));
  if (!present.Bool(0, 0)) {
    if (present.Bool(0, 1)) {
      return absl::FailedPreconditionError(absl::StrCat(
          where,
          "not a tcpcal database: it has tables named like tcpcal's "
          "(tool_heads, tool_records, robot_model_heads, robot_models) but "
          "no tcpcal_schema table; use another database, or another schema "
          "(options=-csearch_path%3DNAME in the URI)"));
    }
    TCPCAL_PG_RETURN_IF_ERROR(c.Exec(kCreateSchemaTable).status());
    TCPCAL_PG_RETURN_IF_ERROR(c.Exec(kInitSchemaRow).status());
  }
  TCPCAL_PG_ASSIGN_OR_RETURN(Result row, c.Exec(kSchemaVersion));
  if (row.rows() != 1 || row.Null(0, 0)) {
    return absl::FailedPreconditionError(
        absl::StrCat(where, "tcpcal_schema holds ", row.rows(),
                     " rows, expected one (the schema version)"));
  }
  const int64_t version = row.Int(0, 0);
  if (version > kLatestVersion) {
    return absl::FailedPreconditionError(
        absl::StrCat(where, "schema version ", version,
                     " is newer than this tcpcal supports (", kLatestVersion,
                     "); it was written by a newer tcpcal, use that one"));
  }
  if (version == kLatestVersion) return txn.Commit();
  for (int64_t v = version; v < kLatestVersion; ++v) {
    for (const char* const* sql = kMigrations[v].begin;
         sql != kMigrations[v].end; ++sql) {
      absl::Status status = c.Exec(*sql).status();
      if (!status.ok()) {
        return absl::Status(status.code(),
                            absl::StrCat("migration to schema version ", v + 1,
                                         ": ", status.message()));
      }
    }
  }
  TCPCAL_PG_RETURN_IF_ERROR(
      c.Exec(kSetSchemaVersion, Params().Int4(kLatestVersion)).status());
  return txn.Commit();
}

}  // namespace

int PostgresStore::LatestSchemaVersion() { return kLatestVersion; }

PostgresStore::PostgresStore(std::string uri,
                             const PostgresStoreOptions& options)
    : uri_(std::move(uri)),
      described_(RedactPostgresUri(uri_)),
      pool_(std::make_unique<Pool>(uri_, described_, options)) {}

PostgresStore::~PostgresStore() { (void)Close(); }

absl::Status PostgresStore::Close() {
  pool_->Close();
  return absl::OkStatus();
}

absl::Status PostgresStore::Ping() { return pool_->Ping(); }

std::string PostgresStore::Describe() const {
  return absl::StrCat("PostgreSQL ", described_);
}

namespace {

// Runs fn(connection, &retry_ok) on a pooled connection. When the
// connection turns out dead and it was an old one (the server restarted
// since it was opened), fn runs once more on a new connection, unless fn
// cleared retry_ok (a COMMIT whose outcome is unknown).
template <typename T, typename Fn>
absl::StatusOr<T> RunOnPool(PostgresStore::Pool& pool, Fn fn) {
  for (int attempt = 0;; ++attempt) {
    bool fresh = false;
    absl::StatusOr<std::unique_ptr<Connection>> c = pool.Acquire(&fresh);
    if (!c.ok()) return c.status();
    bool retry_ok = true;
    absl::StatusOr<T> result = fn(**c, &retry_ok);
    const bool lost = (*c)->Broken();
    pool.Release(*std::move(c));
    if (result.ok() || !lost) return result;
    pool.DropIdle();
    if (fresh || attempt > 0 || !retry_ok) return result;
  }
}

}  // namespace

absl::StatusOr<v1::ToolRecord> PostgresStore::Save(
    const v1::ToolRecord& record, const DriftLimitValues& limit) {
  TCPCAL_PG_RETURN_IF_ERROR(ValidateRecord(record));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", record.robot()));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("tool", record.tool()));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("request_id", record.request_id()));
  v1::ToolRecord in = record;
  if (in.kind() == v1::RECORD_KIND_UNSPECIFIED) {
    in.set_kind(v1::RECORD_KIND_CAD);
  }
  in.clear_drift();
  return RunOnPool<v1::ToolRecord>(
      *pool_,
      [&](Connection& c, bool* retry_ok) -> absl::StatusOr<v1::ToolRecord> {
        v1::ToolRecord out = in;
        // BEGIN with the tool's lock, its next revision and time: the
        // save takes three round trips in all (this, the read below, the
        // insert with COMMIT).
        absl::StatusOr<Result> locked;
        Transaction txn(c, kLockToolHead,
                        Params().Text(out.robot()).Text(out.tool()), &locked);
        TCPCAL_PG_RETURN_IF_ERROR(txn.status());
        TCPCAL_PG_ASSIGN_OR_RETURN(Result head, std::move(locked));
        out.set_revision(head.Int(0, 0));
        out.set_saved_at_us(head.Int(0, 1));
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result rows,
            c.Exec(kFirstAttemptAndPrevious, Params()
                                                 .Text(out.robot())
                                                 .Text(out.tool())
                                                 .Text(out.request_id())));
        std::optional<v1::ToolRecord> previous;
        for (int i = 0; i < rows.rows(); ++i) {
          TCPCAL_PG_ASSIGN_OR_RETURN(v1::ToolRecord r,
                                     ParseRecord(rows.Bytes(i, 0), c));
          if (!rows.Bool(i, 1)) {
            previous = std::move(r);
            continue;
          }
          // A retried save: what its first attempt stored. The rollback
          // (Transaction's destructor) undoes the revision taken above.
          if (r.kind() == v1::RECORD_KIND_DELETION) {
            return RequestIdTaken(r, /*for_deletion=*/false);
          }
          return r;
        }
        if (previous) {
          *out.mutable_drift() = ComputeDrift(*previous, out, limit);
        } else {
          out.mutable_drift()->set_has_previous(false);  // present, all zero
        }
        // Once COMMIT is sent, a broken connection leaves its outcome
        // unknown: only a request id makes another attempt safe.
        *retry_ok = !out.request_id().empty();
        absl::Status committed =
            txn.CommitAfter(kInsertTool, InsertToolParams(out));
        if (!committed.ok() && c.Broken() && out.request_id().empty()) {
          return absl::UnavailableError(absl::StrCat(
              committed.message(),
              "; the connection broke during COMMIT, so whether this save "
              "was stored is unknown (saves with a request id can be retried "
              "safely)"));
        }
        TCPCAL_PG_RETURN_IF_ERROR(committed);
        return out;
      });
}

absl::StatusOr<v1::ToolRecord> PostgresStore::Get(const std::string& robot,
                                                  const std::string& tool) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("tool", tool));
  return RunOnPool<v1::ToolRecord>(
      *pool_, [&](Connection& c, bool*) -> absl::StatusOr<v1::ToolRecord> {
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result r,
            c.Exec(kLatestToolRecord, Params().Text(robot).Text(tool)));
        if (r.rows() == 0) return NoTool(robot, tool);
        TCPCAL_PG_ASSIGN_OR_RETURN(v1::ToolRecord record,
                                   ParseRecord(r.Bytes(0, 0), c));
        if (record.kind() == v1::RECORD_KIND_DELETION) {
          return DeletedTool(robot, tool, record.revision());
        }
        return record;
      });
}

absl::StatusOr<std::vector<v1::ToolRecord>> PostgresStore::List(
    const std::string& robot) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  return RunOnPool<std::vector<v1::ToolRecord>>(
      *pool_,
      [&](Connection& c, bool*) -> absl::StatusOr<std::vector<v1::ToolRecord>> {
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result r, robot.empty() ? c.Exec(kListFleet)
                                    : c.Exec(kListRobot, Params().Text(robot)));
        return Records(r, c);
      });
}

absl::StatusOr<std::vector<v1::ToolRecord>> PostgresStore::History(
    const std::string& robot, const std::string& tool) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("tool", tool));
  return RunOnPool<std::vector<v1::ToolRecord>>(
      *pool_,
      [&](Connection& c, bool*) -> absl::StatusOr<std::vector<v1::ToolRecord>> {
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result r, c.Exec(kToolHistory, Params().Text(robot).Text(tool)));
        if (r.rows() == 0) return NoTool(robot, tool);
        return Records(r, c);
      });
}

absl::StatusOr<ToolPage> PostgresStore::ListPage(const std::string& robot,
                                                 const std::string& after_robot,
                                                 const std::string& after_tool,
                                                 int limit) {
  if (limit < 1) return absl::InvalidArgumentError("page size: below 1");
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("page robot", after_robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("page tool", after_tool));
  return RunOnPool<ToolPage>(
      *pool_, [&](Connection& c, bool*) -> absl::StatusOr<ToolPage> {
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result r,
            robot.empty()
                ? c.Exec(kListFleetPage, Params()
                                             .Text(after_robot)
                                             .Text(after_tool)
                                             .Int8(int64_t{limit} + 1))
                : c.Exec(kListRobotPage, Params()
                                             .Text(robot)
                                             .Text(after_tool)
                                             .Int8(int64_t{limit} + 1)));
        TCPCAL_PG_ASSIGN_OR_RETURN(std::vector<v1::ToolRecord> records,
                                   Records(r, c));
        ToolPage page;
        page.more = static_cast<int>(records.size()) > limit;
        if (page.more) records.resize(limit);
        page.records = std::move(records);
        return page;
      });
}

absl::StatusOr<ToolPage> PostgresStore::HistoryPage(const std::string& robot,
                                                    const std::string& tool,
                                                    int64_t after_revision,
                                                    int limit) {
  if (limit < 1) return absl::InvalidArgumentError("page size: below 1");
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("tool", tool));
  return RunOnPool<ToolPage>(
      *pool_, [&](Connection& c, bool*) -> absl::StatusOr<ToolPage> {
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result r, c.Exec(kToolHistoryPage, Params()
                                                   .Text(robot)
                                                   .Text(tool)
                                                   .Int8(after_revision)
                                                   .Int8(int64_t{limit} + 1)));
        if (r.rows() == 0) {
          TCPCAL_PG_ASSIGN_OR_RETURN(
              Result exists,
              c.Exec(kToolHeadExists, Params().Text(robot).Text(tool)));
          if (exists.rows() == 0) return NoTool(robot, tool);
        }
        TCPCAL_PG_ASSIGN_OR_RETURN(std::vector<v1::ToolRecord> records,
                                   Records(r, c));
        ToolPage page;
        page.more = static_cast<int>(records.size()) > limit;
        if (page.more) records.resize(limit);
        page.records = std::move(records);
        return page;
      });
}

absl::StatusOr<v1::ToolRecord> PostgresStore::Delete(
    const std::string& robot, const std::string& tool, const std::string& note,
    const std::string& request_id, const std::string& saved_by) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("robot", robot));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("tool", tool));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("request_id", request_id));
  return RunOnPool<v1::ToolRecord>(
      *pool_,
      [&](Connection& c, bool* retry_ok) -> absl::StatusOr<v1::ToolRecord> {
        Transaction txn(c);
        TCPCAL_PG_RETURN_IF_ERROR(txn.status());
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result head,
            c.Exec(kToolHeadForUpdate, Params().Text(robot).Text(tool)));
        if (head.rows() == 0) return NoTool(robot, tool);
        TCPCAL_PG_ASSIGN_OR_RETURN(std::optional<v1::ToolRecord> first,
                                   ByRequestId(c, robot, tool, request_id));
        if (first) {
          if (first->kind() != v1::RECORD_KIND_DELETION) {
            return RequestIdTaken(*first, /*for_deletion=*/true);
          }
          return *std::move(first);
        }
        if (head.Int(0, 1) == v1::RECORD_KIND_DELETION) {
          return AlreadyDeletedTool(robot, tool, head.Int(0, 0));
        }
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result bumped,
            c.Exec(kBumpToolHead, Params().Text(robot).Text(tool)));
        const int64_t revision = bumped.Int(0, 0);
        v1::ToolRecord out;
        out.set_robot(robot);
        out.set_tool(tool);
        out.set_revision(revision);
        out.set_kind(v1::RECORD_KIND_DELETION);
        out.set_saved_at_us(bumped.Int(0, 1));
        out.set_note(note);
        out.set_request_id(request_id);
        out.set_saved_by(saved_by);
        *retry_ok = !request_id.empty();
        TCPCAL_PG_RETURN_IF_ERROR(
            txn.CommitAfter(kInsertTool, InsertToolParams(out)));
        return out;
      });
}

absl::StatusOr<RobotModelEntry> PostgresStore::SaveModel(
    const std::string& name, const std::string& model,
    const std::string& note) {
  if (name.empty()) return absl::InvalidArgumentError("name: empty");
  if (model.empty()) return absl::InvalidArgumentError("model: empty");
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("name", name));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("note", note));
  return RunOnPool<RobotModelEntry>(
      *pool_,
      [&](Connection& c, bool* retry_ok) -> absl::StatusOr<RobotModelEntry> {
        Transaction txn(c);
        TCPCAL_PG_RETURN_IF_ERROR(txn.status());
        TCPCAL_PG_ASSIGN_OR_RETURN(Result head,
                                   c.Exec(kLockModelHead, Params().Text(name)));
        RobotModelEntry e;
        e.name = name;
        e.revision = head.Int(0, 0);
        e.saved_at_us = head.Int(0, 1);
        e.model = model;
        e.note = note;
        TCPCAL_PG_RETURN_IF_ERROR(InsertModel(c, e));
        *retry_ok = false;  // no request id: a second attempt would add one
        TCPCAL_PG_RETURN_IF_ERROR(txn.Commit());
        return e;
      });
}

absl::StatusOr<RobotModelEntry> PostgresStore::GetModel(
    const std::string& name) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("name", name));
  return RunOnPool<RobotModelEntry>(
      *pool_, [&](Connection& c, bool*) -> absl::StatusOr<RobotModelEntry> {
        TCPCAL_PG_ASSIGN_OR_RETURN(Result r,
                                   c.Exec(kLatestModel, Params().Text(name)));
        if (r.rows() == 0) return NoModel(name);
        RobotModelEntry e = ModelEntry(r, 0);
        if (e.deleted) return DeletedModel(name, e.revision);
        return e;
      });
}

absl::StatusOr<std::vector<RobotModelEntry>> PostgresStore::ListModels() {
  return RunOnPool<std::vector<RobotModelEntry>>(
      *pool_,
      [&](Connection& c,
          bool*) -> absl::StatusOr<std::vector<RobotModelEntry>> {
        TCPCAL_PG_ASSIGN_OR_RETURN(Result r, c.Exec(kListModels));
        return ModelEntries(r);
      });
}

absl::StatusOr<std::vector<RobotModelEntry>> PostgresStore::ModelHistory(
    const std::string& name) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("name", name));
  return RunOnPool<std::vector<RobotModelEntry>>(
      *pool_,
      [&](Connection& c,
          bool*) -> absl::StatusOr<std::vector<RobotModelEntry>> {
        TCPCAL_PG_ASSIGN_OR_RETURN(Result r,
                                   c.Exec(kModelHistory, Params().Text(name)));
        if (r.rows() == 0) return NoModel(name);
        return ModelEntries(r);
      });
}

absl::StatusOr<RobotModelEntry> PostgresStore::DeleteModel(
    const std::string& name, const std::string& note) {
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("name", name));
  TCPCAL_PG_RETURN_IF_ERROR(CheckText("note", note));
  return RunOnPool<RobotModelEntry>(
      *pool_,
      [&](Connection& c, bool* retry_ok) -> absl::StatusOr<RobotModelEntry> {
        Transaction txn(c);
        TCPCAL_PG_RETURN_IF_ERROR(txn.status());
        TCPCAL_PG_ASSIGN_OR_RETURN(
            Result head, c.Exec(kModelHeadForUpdate, Params().Text(name)));
        if (head.rows() == 0) return NoModel(name);
        if (head.Bool(0, 1)) return AlreadyDeletedModel(name, head.Int(0, 0));
        TCPCAL_PG_ASSIGN_OR_RETURN(Result bumped,
                                   c.Exec(kBumpModelHead, Params().Text(name)));
        RobotModelEntry e;
        e.name = name;
        e.revision = bumped.Int(0, 0);
        e.saved_at_us = bumped.Int(0, 1);
        e.note = note;
        e.deleted = true;
        TCPCAL_PG_RETURN_IF_ERROR(InsertModel(c, e));
        *retry_ok = false;
        TCPCAL_PG_RETURN_IF_ERROR(txn.Commit());
        return e;
      });
}

absl::StatusOr<std::unique_ptr<PostgresStore>> OpenPostgresStore(
    const std::string& uri, const PostgresStoreOptions& options) {
  if (!IsPostgresUri(uri)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "database '", RedactPostgresUri(uri),
        "': not a PostgreSQL URI (postgresql://USER@HOST:PORT/DATABASE)"));
  }
  if (options.connections < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "database connections: ", options.connections, ", expected >= 1"));
  }
  if (PQisthreadsafe() == 0) {
    return absl::FailedPreconditionError(
        "the libpq library was built without thread support");
  }
  std::unique_ptr<PostgresStore> store(new PostgresStore(uri, options));
  bool fresh = false;
  absl::StatusOr<std::unique_ptr<Connection>> c = store->pool_->Acquire(&fresh);
  if (!c.ok()) return c.status();
  const std::string where = absl::StrCat("database ", store->described_, ": ");
  absl::Status status;
  if (PQserverVersion((*c)->get()) < 100000) {
    status = absl::FailedPreconditionError(
        absl::StrCat(where, "PostgreSQL ", PQserverVersion((*c)->get()),
                     " is too old; tcpcal needs version 10 or newer"));
  }
  const char* encoding = PQparameterStatus((*c)->get(), "server_encoding");
  if (status.ok() && (encoding == nullptr || std::string(encoding) != "UTF8")) {
    status = absl::FailedPreconditionError(absl::StrCat(
        where, "the database's encoding is ", encoding ? encoding : "unknown",
        "; tcpcal needs UTF8 (createdb --encoding=UTF8)"));
  }
  if (status.ok()) status = Migrate(**c);
  store->pool_->Release(*std::move(c));
  if (!status.ok()) return status;
  return store;
}

}  // namespace tcpcal
