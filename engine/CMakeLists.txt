# The engine edge: the one proto <-> solver conversion and parallel batch
# solving, shared by the local CLI and the gRPC service. No gRPC.
add_library(tcpcal_engine
  batch.cc
  convert.cc
)
add_library(tcpcal::engine ALIAS tcpcal_engine)
target_include_directories(tcpcal_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_engine
  PUBLIC tcpcal::proto tcpcal::solver Threads::Threads absl::span
         absl::status absl::strings absl::str_format
  PRIVATE tcpcal::controllers
)
