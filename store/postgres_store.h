// The tool library and the robot-model library on a PostgreSQL server
// (libpq), for several tcpcal-server replicas sharing one library.
//
// Concurrency across servers. Every transaction runs at READ COMMITTED. A
// tool has one row in tool_heads holding its latest revision; a save or a
// deletion first takes that row's lock (INSERT ... ON CONFLICT DO UPDATE,
// which creates the row for a new tool and locks it otherwise; a deletion
// SELECTs it FOR UPDATE) and raises the revision in the same statement, so
// the saves and deletions of one tool, from any number of servers, follow
// each other one at a time in revision order:
//   - revisions are gap-free and unique: a transaction that fails or is
//     rolled back takes its increment with it (no sequence is used);
//   - no lost update: the request-id check and the read of the previous
//     record (for the drift) happen after the lock, and at READ COMMITTED
//     each statement sees every transaction committed before it started, so
//     they see the record this save really follows;
//   - every reader sees one order: a record becomes visible together with
//     its head row, at its commit.
// saved_at_us comes from the database server's clock (one clock for every
// replica), never smaller than the tool's previous record's.
//
// Connections: a bounded pool, opened on demand. A call waits for a free
// connection up to acquire_timeout, then fails with UNAVAILABLE. A
// connection found dead (the database restarted) is dropped and the call is
// tried once more on a new one; a database that is down fails the calls
// that need it with UNAVAILABLE, and the store recovers by itself when it is
// back. Statements, lock waits and idle transactions have server-side
// timeouts, and TCP keepalives detect a vanished server.
//
// Schema: versioned in the table tcpcal_schema; the migrations of
// postgres_store.cc are applied at open, in one transaction under an
// advisory lock (so replicas starting together do not race). A database of
// a newer tcpcal is refused, and so is one holding tables of these names
// that tcpcal did not create. The tables live in the first schema of the
// connection's search_path (e.g. options=-csearch_path%3Dtcpcal in the URI).
// The database's encoding must be UTF8; robot, tool and model names sort
// byte-wise (COLLATE "C"), as in SQLite.
#ifndef TCPCAL_STORE_POSTGRES_STORE_H_
#define TCPCAL_STORE_POSTGRES_STORE_H_

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "store/store.h"

namespace tcpcal {

struct PostgresStoreOptions {
  // Connections in the pool: calls beyond this many wait for one.
  int connections = 4;
  // How long a call waits for a free connection before UNAVAILABLE.
  std::chrono::milliseconds acquire_timeout{10000};
  // Connection defaults; the URI's own values win (connect_timeout=...).
  int connect_timeout_s = 5;
  // Server-side limits set on every connection: one statement, one wait
  // for a lock (e.g. a tool locked by a stuck save), and a transaction left
  // idle by a frozen client (which would hold its tool's lock).
  std::chrono::milliseconds statement_timeout{30000};
  std::chrono::milliseconds lock_timeout{10000};
  std::chrono::milliseconds idle_in_transaction_timeout{30000};
  // Ping's own connection: its connect and statement timeouts.
  int ping_connect_timeout_s = 2;
  std::chrono::milliseconds ping_timeout{2000};
};

class PostgresStore : public Store {
 public:
  // The schema version this build writes (the number of migrations).
  static int LatestSchemaVersion();

  ~PostgresStore() override;
  PostgresStore(const PostgresStore&) = delete;
  PostgresStore& operator=(const PostgresStore&) = delete;

  // Store
  absl::Status Ping() override;
  std::string Describe() const override;
  absl::Status Close() override;

  // ToolStore
  absl::StatusOr<v1::ToolRecord> Save(const v1::ToolRecord& record,
                                      const DriftLimitValues& limit) override;
  absl::StatusOr<v1::ToolRecord> Get(const std::string& robot,
                                     const std::string& tool) override;
  absl::StatusOr<std::vector<v1::ToolRecord>> List(
      const std::string& robot) override;
  absl::StatusOr<std::vector<v1::ToolRecord>> History(
      const std::string& robot, const std::string& tool) override;
  absl::StatusOr<ToolPage> ListPage(const std::string& robot,
                                    const std::string& after_robot,
                                    const std::string& after_tool,
                                    int limit) override;
  absl::StatusOr<ToolPage> HistoryPage(const std::string& robot,
                                       const std::string& tool,
                                       int64_t after_revision,
                                       int limit) override;
  absl::StatusOr<v1::ToolRecord> Delete(const std::string& robot,
                                        const std::string& tool,
                                        const std::string& note,
                                        const std::string& request_id,
                                        const std::string& saved_by) override;

  // RobotModelStore
  absl::StatusOr<RobotModelEntry> SaveModel(const std::string& name,
                                            const std::string& model,
                                            const std::string& note) override;
  absl::StatusOr<RobotModelEntry> GetModel(const std::string& name) override;
  absl::StatusOr<std::vector<RobotModelEntry>> ListModels() override;
  absl::StatusOr<std::vector<RobotModelEntry>> ModelHistory(
      const std::string& name) override;
  absl::StatusOr<RobotModelEntry> DeleteModel(const std::string& name,
                                              const std::string& note) override;

  class Connection;  // postgres_store.cc
  class Pool;

 private:
  friend absl::StatusOr<std::unique_ptr<PostgresStore>> OpenPostgresStore(
      const std::string& uri, const PostgresStoreOptions& options);
  PostgresStore(std::string uri, const PostgresStoreOptions& options);

  const std::string uri_;
  const std::string described_;  // uri_ without the password
  std::unique_ptr<Pool> pool_;
};

// True for the values of --db that name a PostgreSQL database:
// postgresql://... and postgres://... URIs.
bool IsPostgresUri(const std::string& db);

// The URI with its password (user:PASSWORD@ or password=...) replaced by
// "***", for logs and messages.
std::string RedactPostgresUri(const std::string& uri);

// Connects (libpq URI: user, password, host, port, database, sslmode and
// the rest of libpq's parameters pass through), checks the server and the
// database's encoding, applies the migrations. Errors name the URI without
// its password, and give libpq's or the server's message.
absl::StatusOr<std::unique_ptr<PostgresStore>> OpenPostgresStore(
    const std::string& uri,
    const PostgresStoreOptions& options = PostgresStoreOptions());

}  // namespace tcpcal

#endif  // TCPCAL_STORE_POSTGRES_STORE_H_
