# The tool library and robot-model library: the interface (store.h), drift,
# the embedded SQLite implementation and the PostgreSQL one (libpq), and
# OpenStore, which picks one from the --db value. No gRPC.
add_library(tcpcal_store
  drift.cc
  open_store.cc
  postgres_store.cc
  sqlite_store.cc
  store_common.cc
)
add_library(tcpcal::store ALIAS tcpcal_store)
target_include_directories(tcpcal_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_store
  PUBLIC tcpcal::proto absl::status absl::statusor absl::strings
  PRIVATE SQLite::SQLite3 PkgConfig::LIBPQ Eigen3::Eigen
)
