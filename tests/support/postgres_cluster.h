// A throwaway PostgreSQL server for tests and benchmarks: initdb into a
// fresh temporary folder, postgres listening only on a Unix socket in that
// folder (no TCP port, so concurrent clusters never collide), stopped and
// removed when the object goes.
//
// PostgreSQL refuses to run as root: when this process is root, initdb and
// postgres run as the user "nobody" (uid 65534 if there is no such entry),
// in a folder that user owns. postgres is a direct child with a parent-death
// signal (SIGQUIT, PostgreSQL's immediate shutdown), so even a test process
// that is killed does not leave its server running. The parent-death signal
// follows the thread that started the server: start it from a thread that
// lives as long as the object (the main thread, in tests).
//
// The superuser is "tcpcal" with trust authentication on the socket; the
// database "postgres" is the one to use, one schema per test
// (CreateSchema, then Uri(schema)).
#ifndef TCPCAL_TESTS_SUPPORT_POSTGRES_CLUSTER_H_
#define TCPCAL_TESTS_SUPPORT_POSTGRES_CLUSTER_H_

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace tcpcal {
namespace testing {

// The folder of PostgreSQL's server binaries (initdb, postgres, pg_ctl):
// `pg_config --bindir` when it has them (Debian's pg_config gives
// /usr/lib/postgresql/N/bin), else the newest /usr/lib/postgresql/*/bin
// that does. Empty, with *error, when there is none.
std::string FindPostgresBinDir(std::string* error);

struct PostgresClusterOptions {
  // false: fsync and full_page_writes off, which makes commits cheap; what
  // they protect against (losing the machine) is not what a test looks
  // at. true: PostgreSQL's defaults, for measurements.
  bool durable = false;
  int max_connections = 100;
  // How long initdb and the start may take together.
  std::chrono::milliseconds start_timeout = std::chrono::seconds(120);
};

class PostgresCluster {
 public:
  // initdb and start; check ok(). Not thread-safe.
  explicit PostgresCluster(const PostgresClusterOptions& options = {});
  // Stops the server (Stop) and removes the folder, unless Keep() was
  // called.
  ~PostgresCluster();
  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;

  // False when initdb or the start failed; error() says why, with the end
  // of the server's log.
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

  // postgresql:///postgres?host=DIR&user=tcpcal, and with a schema also
  // &options=-csearch_path%3DSCHEMA (so a store's tables go there).
  std::string Uri(const std::string& schema = "") const;

  // Makes a new, empty schema named after prefix (lower case, [a-z0-9_],
  // with a counter) and returns its name; empty with *error on failure.
  std::string CreateSchema(const std::string& prefix, std::string* error);

  // Runs sql as the superuser on the database postgres (a connection of
  // its own): "" when it succeeded, else the error message.
  std::string Exec(const std::string& sql) const;
  // The first column of the first row as text ("" when no row); *error is
  // set on failure.
  std::string Query(const std::string& sql, std::string* error) const;

  // Fast shutdown (SIGINT: sessions are ended, open transactions rolled
  // back), then SIGQUIT and SIGKILL if it does not exit. True once stopped.
  bool Stop();
  // Starts the server again on the same folder and socket (after Stop);
  // waits until it accepts connections. False with error().
  bool Start();
  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

  const std::filesystem::path& dir() const { return dir_; }
  std::string LogTail(size_t max_bytes = 3000) const;
  void Keep() { keep_ = true; }

 private:
  bool Fail(const std::string& message);

  PostgresClusterOptions options_;
  std::string bin_;
  std::filesystem::path dir_;
  bool drop_privileges_ = false;
  uid_t uid_ = 0;
  gid_t gid_ = 0;
  pid_t pid_ = -1;
  bool ok_ = false;
  bool keep_ = false;
  std::string error_;
  int schemas_ = 0;
};

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_POSTGRES_CLUSTER_H_
