#include "store/open_store.h"

#include <utility>

#include "store/sqlite_store.h"

namespace tcpcal {

absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& db, const OpenStoreOptions& options) {
  if (IsPostgresUri(db)) {
    absl::StatusOr<std::unique_ptr<PostgresStore>> store =
        OpenPostgresStore(db, options.postgres);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(*std::move(store));
  }
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = OpenSqliteStore(db);
  if (!store.ok()) return store.status();
  return std::unique_ptr<Store>(*std::move(store));
}

}  // namespace tcpcal
