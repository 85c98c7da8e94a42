// The tool library a server's --db names: a postgresql:// (or postgres://)
// URI selects the PostgreSQL store, another URI is refused
// (INVALID_ARGUMENT), anything else is the path of an SQLite file.
#ifndef TCPCAL_STORE_OPEN_STORE_H_
#define TCPCAL_STORE_OPEN_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "store/postgres_store.h"
#include "store/store.h"

namespace tcpcal {

struct OpenStoreOptions {
  // For a PostgreSQL URI (see postgres_store.h); unused for SQLite.
  PostgresStoreOptions postgres;
  // SQLite: create the file's missing folders (the server does for its
  // default, var/tcpcal.db, only); otherwise a missing folder is an error.
  bool create_parent_directories = false;
};

// Whether db starts with a URI scheme ("NAME:"); OpenStore refuses those
// that are not PostgreSQL's rather than take them for a file name.
bool LooksLikeUri(const std::string& db);

absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& db, const OpenStoreOptions& options = {});

}  // namespace tcpcal

#endif  // TCPCAL_STORE_OPEN_STORE_H_
