// The tool library a server's --db names: a postgresql:// (or postgres://)
// URI selects the PostgreSQL store, anything else is the path of an SQLite
// file.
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
};

absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& db, const OpenStoreOptions& options = {});

}  // namespace tcpcal

#endif  // TCPCAL_STORE_OPEN_STORE_H_
