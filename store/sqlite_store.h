// The embedded SQLite store: the tool library and the robot-model library in
// one database file.
//
// Durability: WAL journal, synchronous=FULL, one BEGIN IMMEDIATE transaction
// per save; a save returns only after its COMMIT did. Every record is kept
// whole (the serialized proto) beside indexed key columns, append-only:
// deletions are records too.
//
// Concurrency: safe from any number of threads. Writes go through one
// connection under a mutex; reads (Get, List, History and the model
// equivalents) through a second, query-only connection under its own mutex,
// so a read never waits for a save's fsync. Several stores (or processes) may
// open the same file; they wait for each other's write transactions up to
// the busy timeout, then fail with UNAVAILABLE. Because a write
// transaction holds the file's one write lock from its first statement, a
// save's request-id check, revision and drift can never interleave with
// another save's: revisions are gap-free and no update is lost.
//
// Schema: versioned with PRAGMA user_version; the ordered migrations of
// sqlite_store.cc are applied at open in one transaction. A database written
// by a newer tcpcal (a higher user_version) is refused, and so is an SQLite
// file of another application.
#ifndef TCPCAL_STORE_SQLITE_STORE_H_
#define TCPCAL_STORE_SQLITE_STORE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "store/store.h"

namespace tcpcal {

struct SqliteStoreOptions {
  // How long a write (or the open) waits for another connection's write
  // transaction before giving up with UNAVAILABLE.
  int busy_timeout_ms = 10000;
  // Serve reads from a second connection (see above). false: every call
  // shares the writer connection and its mutex (kept for measurements).
  bool reader_connection = true;
  // Create the file's missing parent folders; otherwise a missing folder
  // is FAILED_PRECONDITION naming it.
  bool create_parent_directories = false;
};

class SqliteStore : public Store {
 public:
  // The schema version this build writes (the number of migrations).
  static int LatestSchemaVersion();

  // Closes (see Close); errors at this point are ignored.
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  // Finalizes the cached statements, checkpoints the WAL (passively: it does
  // not wait for other connections) and closes the connections. Idempotent.
  // Later calls fail with FAILED_PRECONDITION; it must not run concurrently
  // with other calls (stop the callers first).
  absl::Status Close() override;

  const std::string& path() const { return path_; }

  // Store. Ping is OK while the store is open (the file is local).
  absl::Status Ping() override;
  std::string Describe() const override;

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

  class Connection;  // sqlite_store.cc

 private:
  friend absl::StatusOr<std::unique_ptr<SqliteStore>> OpenSqliteStore(
      const std::string& path, const SqliteStoreOptions& options);
  SqliteStore(std::string path, std::unique_ptr<Connection> writer,
              std::unique_ptr<Connection> reader);
  Connection& reader() { return reader_ ? *reader_ : *writer_; }

  std::string path_;
  std::unique_ptr<Connection> writer_;
  std::unique_ptr<Connection> reader_;  // null: reads use writer_
};

// Opens or creates the database at path (its folder must exist unless
// options.create_parent_directories), applies the migrations, sets WAL +
// synchronous=FULL + the busy timeout. Errors name the path and SQLite's
// message.
absl::StatusOr<std::unique_ptr<SqliteStore>> OpenSqliteStore(
    const std::string& path);
absl::StatusOr<std::unique_ptr<SqliteStore>> OpenSqliteStore(
    const std::string& path, const SqliteStoreOptions& options);

}  // namespace tcpcal

#endif  // TCPCAL_STORE_SQLITE_STORE_H_
