# The command-line conventions of tcpcal and tcpcal-bench: cli11_flags.h on
# CLI11 (header-only, Debian libcli11-dev), and FlagSet (flags.h, plain C++)
# until tcpcal-bench has moved off it. GLOBAL: the headers' users elsewhere
# in the tree link CLI11::CLI11 through tcpcal::flags.
find_package(CLI11 2.1 REQUIRED GLOBAL)
add_library(tcpcal_flags
  cli11_flags.cc
  flags.cc
)
add_library(tcpcal::flags ALIAS tcpcal_flags)
target_include_directories(tcpcal_flags PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_flags PUBLIC CLI11::CLI11 PRIVATE absl::strings)

# The tcpcal command line.
add_library(tcpcal_cli
  cli.cc
  cli_tools.cc
  output.cc
)
add_library(tcpcal::cli ALIAS tcpcal_cli)
target_include_directories(tcpcal_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli
  PUBLIC tcpcal::io tcpcal::client tcpcal::engine absl::strings
         absl::str_format absl::time
  PRIVATE tcpcal::flags
)

add_executable(tcpcal tcpcal_main.cc)
target_link_libraries(tcpcal PRIVATE tcpcal::cli glog::glog)
