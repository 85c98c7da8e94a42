#include "store/open_store.h"

#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "store/sqlite_store.h"

namespace tcpcal {

bool LooksLikeUri(const std::string& db) {
  // RFC 3986's scheme: a letter, then letters, digits, '+', '-', '.'; then
  // ':'. A path with a colon later on (x/a:b) is not one.
  const size_t colon = db.find(':');
  if (colon == std::string::npos || colon == 0) return false;
  if (!absl::ascii_isalpha(static_cast<unsigned char>(db[0]))) return false;
  for (size_t i = 1; i < colon; ++i) {
    const unsigned char c = static_cast<unsigned char>(db[i]);
    if (!absl::ascii_isalnum(c) && c != '+' && c != '-' && c != '.') {
      return false;
    }
  }
  return true;
}

absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& db, const OpenStoreOptions& options) {
  if (IsPostgresUri(db)) {
    absl::StatusOr<std::unique_ptr<PostgresStore>> store =
        OpenPostgresStore(db, options.postgres);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(*std::move(store));
  }
  if (LooksLikeUri(db)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "database '", db,
        "': looks like a URI, but the only URIs tcpcal "
        "supports are postgresql:// and postgres://; an SQLite tool library "
        "is a file path (e.g. var/tcpcal.db)"));
  }
  SqliteStoreOptions sqlite;
  sqlite.create_parent_directories = options.create_parent_directories;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store =
      OpenSqliteStore(db, sqlite);
  if (!store.ok()) return store.status();
  return std::unique_ptr<Store>(*std::move(store));
}

}  // namespace tcpcal
