// The tool library and the robot-model library behind small interfaces, so
// that the gRPC service does not depend on the database behind them: the
// embedded SQLite file (sqlite_store.h) or a PostgreSQL server that several
// tcpcal-server replicas share (postgres_store.h); open_store.h picks one
// from the --db value. Every method is safe to call from many threads at
// once, and from several stores (processes) on one database at once: the
// guarantees below hold across them.
//
// Listings come whole (List, History) or by pages (ListPage, HistoryPage: a
// keyset on (robot, tool), resp. revision). A call's deadline reaches the
// store through ScopedStoreDeadline: the waits for a lock or a connection
// end before it with UNAVAILABLE.
#ifndef TCPCAL_STORE_STORE_H_
#define TCPCAL_STORE_STORE_H_

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {

// The drift limit in force for one save. A value <= 0 switches that limit
// off. The defaults: 1 mm is well above the repeatability of a good TCP
// calibration (typically 0.1-0.3 mm) and below what a bent tool shows; 5
// combined standard deviations is far outside what noise alone produces
// (for Gaussian errors with an isotropic covariance, sigmas is chi-distributed
// with 3 degrees of freedom: P(sigmas > 5) is about 1.5e-5), so a flagged
// drift is a real change of the tool, not of the measurement.
struct DriftLimitValues {
  double max_mm = 1.0;
  double max_sigmas = 5.0;
};

// The deadline of the call that a store method runs for, on this thread,
// while the object lives: the store's waits (SQLite's busy wait for the
// write lock; a PostgreSQL connection from the pool, a locked row) give up
// with UNAVAILABLE shortly before it, so that the caller gets the store's
// answer rather than its own deadline. Without one the stores' own timeouts
// apply. Nests: the inner deadline is the one in force.
class ScopedStoreDeadline {
 public:
  explicit ScopedStoreDeadline(std::chrono::system_clock::time_point deadline);
  ~ScopedStoreDeadline();
  ScopedStoreDeadline(const ScopedStoreDeadline&) = delete;
  ScopedStoreDeadline& operator=(const ScopedStoreDeadline&) = delete;

  // How long a wait starting now may last: cap, or less when the deadline
  // in force leaves less (its remaining time less a margin for the answer
  // to get back: a tenth of what was left when the deadline was set, at
  // least 50 ms, at most 200 ms; the same margin for every wait of the
  // call); zero once it is that close.
  static std::chrono::milliseconds WaitBudget(std::chrono::milliseconds cap);

 private:
  std::chrono::system_clock::time_point previous_;
};

// One page of a listing.
struct ToolPage {
  std::vector<v1::ToolRecord> records;
  // More records follow the last one.
  bool more = false;
};

class ToolStore {
 public:
  virtual ~ToolStore() = default;

  // Appends a CALIBRATION, CAD or IMPORTED record (kind UNSPECIFIED -> CAD;
  // the kind is a plain integer column of both schemas, so IMPORTED needed
  // no migration) for
  // (record.robot, record.tool): assigns revision = previous + 1 (1 for a new
  // tool), saved_at_us = now (UTC epoch us), and drift against the tool's most
  // recent non-deletion record (even if it was deleted since; a first record
  // gets a drift with has_previous false), all inside one transaction;
  // returns only after the commit. Any revision, saved_at_us or drift in the
  // argument is ignored. INVALID_ARGUMENT for an empty robot or tool, a
  // missing or non-finite tcp, a covariance that is not 0 or 9 finite values,
  // kind DELETION or an unknown kind.
  //
  // Saves of one tool are serialised, also across stores on one database:
  // revisions are 1, 2, 3, ... without gaps or duplicates, and the drift is
  // against the record the new one actually follows.
  //
  // Idempotence: a non-empty record.request_id names one save of the tool.
  // When the tool already has a record with that request id, Save adds
  // nothing and returns that first record as it was stored (a retried save,
  // whichever server it reaches); ALREADY_EXISTS when that record is a
  // deletion. The check is part of the save's transaction. An empty request
  // id saves every time.
  virtual absl::StatusOr<v1::ToolRecord> Save(
      const v1::ToolRecord& record, const DriftLimitValues& limit) = 0;

  // The tool's current record. NOT_FOUND ("no tool 'T' on robot 'R'", or
  // "tool 'T' on robot 'R' was deleted at revision N") when there is none or
  // the latest is a deletion.
  virtual absl::StatusOr<v1::ToolRecord> Get(const std::string& robot,
                                             const std::string& tool) = 0;

  // The current records of all non-deleted tools of robot (empty robot: the
  // whole fleet), ordered by robot then tool (byte-wise).
  virtual absl::StatusOr<std::vector<v1::ToolRecord>> List(
      const std::string& robot) = 0;

  // Every record of the tool, oldest first, deletions included. NOT_FOUND if
  // the tool never had one.
  virtual absl::StatusOr<std::vector<v1::ToolRecord>> History(
      const std::string& robot, const std::string& tool) = 0;

  // List by pages: at most limit (>= 1) records, in List's order, of the
  // tools after (after_robot, after_tool) (empty strings: from the start).
  // With a robot, after_robot is ignored and the page is that robot's tools
  // after after_tool.
  virtual absl::StatusOr<ToolPage> ListPage(const std::string& robot,
                                            const std::string& after_robot,
                                            const std::string& after_tool,
                                            int limit) = 0;

  // History by pages: at most limit (>= 1) records after revision
  // after_revision (0: from the first). NOT_FOUND if the tool never had a
  // record.
  virtual absl::StatusOr<ToolPage> HistoryPage(const std::string& robot,
                                               const std::string& tool,
                                               int64_t after_revision,
                                               int limit) = 0;

  // Appends a DELETION record (kept in the history, no tcp) and returns it.
  // NOT_FOUND if there is no current record. Ordered with the saves of the
  // tool (the next revision). A non-empty request_id makes it idempotent as
  // Save is: a deletion of the tool with that request id is returned as it
  // was stored; ALREADY_EXISTS when a save of the tool holds that id.
  // saved_by: who deletes it, kept in the record like a save's.
  virtual absl::StatusOr<v1::ToolRecord> Delete(
      const std::string& robot, const std::string& tool,
      const std::string& note, const std::string& request_id,
      const std::string& saved_by) = 0;
};

// One revision of a named robot model.
struct RobotModelEntry {
  std::string name;
  int64_t revision = 0;
  int64_t saved_at_us = 0;
  // Opaque bytes: a serialized v1::RobotModel. Empty for a deletion.
  std::string model;
  std::string note;
  bool deleted = false;
};

class RobotModelStore {
 public:
  virtual ~RobotModelStore() = default;

  // Appends a revision (previous + 1, 1 for a new name) and returns it after
  // the commit. INVALID_ARGUMENT for an empty name or an empty model.
  virtual absl::StatusOr<RobotModelEntry> SaveModel(
      const std::string& name, const std::string& model,
      const std::string& note) = 0;

  // The latest revision; NOT_FOUND if there is none or it is a deletion.
  virtual absl::StatusOr<RobotModelEntry> GetModel(const std::string& name) = 0;

  // The latest revision of every non-deleted model, ordered by name.
  virtual absl::StatusOr<std::vector<RobotModelEntry>> ListModels() = 0;

  // Every revision, oldest first, deletions included; NOT_FOUND if none.
  virtual absl::StatusOr<std::vector<RobotModelEntry>> ModelHistory(
      const std::string& name) = 0;

  // Appends a deletion (kept in the history) and returns it; NOT_FOUND if
  // there is no current model of that name.
  virtual absl::StatusOr<RobotModelEntry> DeleteModel(
      const std::string& name, const std::string& note) = 0;
};

// Both libraries on one database, and what the server needs besides: its
// health and a description for the logs.
class Store : public ToolStore, public RobotModelStore {
 public:
  // OK while the database answers; UNAVAILABLE, with why, while it does not
  // (the server reports NOT_SERVING meanwhile). Quick: it never waits for a
  // connection busy with other calls.
  virtual absl::Status Ping() = 0;

  // What the store is, for logs and messages: the SQLite file's path, or the
  // PostgreSQL URI without its password.
  virtual std::string Describe() const = 0;

  // Releases the database (idempotent); later calls fail with
  // FAILED_PRECONDITION. Must not run concurrently with other calls.
  virtual absl::Status Close() = 0;
};

}  // namespace tcpcal

#endif  // TCPCAL_STORE_STORE_H_
