# The command-line conventions of tcpcal and tcpcal-bench: cli11_flags.h on
# CLI11 (header-only, Debian libcli11-dev). GLOBAL: the headers' users elsewhere
# in the tree link CLI11::CLI11 through tcpcal::flags.
find_package(CLI11 2.1 REQUIRED GLOBAL)
add_library(tcpcal_flags
  cli11_flags.cc
)
add_library(tcpcal::flags ALIAS tcpcal_flags)
target_include_directories(tcpcal_flags PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_flags PUBLIC CLI11::CLI11 PRIVATE absl::strings)

# tcpcal's commands, flags and help, and the helpers behind the tcpcal
# command (plain C++: no protobuf, no gRPC). The helpers are found from the
# running binary: beside it, or in libexec/tcpcal when installed.
include(GNUInstallDirs)
add_library(tcpcal_cli_commands
  commands.cc
  helpers.cc
)
add_library(tcpcal::cli_commands ALIAS tcpcal_cli_commands)
target_include_directories(tcpcal_cli_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli_commands PUBLIC tcpcal::flags)
file(RELATIVE_PATH TCPCAL_LIBEXEC_FROM_BIN
     ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBEXECDIR}/tcpcal)
set_source_files_properties(helpers.cc PROPERTIES COMPILE_DEFINITIONS
  TCPCAL_LIBEXEC_FROM_BIN="${TCPCAL_LIBEXEC_FROM_BIN}")

# The tcpcal command line in process: local solves, exports to the robot
# controllers and the results' output (no gRPC).
add_library(tcpcal_cli
  cli.cc
  controller_io.cc
  json.cc
  library_output.cc
  output.cc
  solve.cc
  table.cc
)
add_library(tcpcal::cli ALIAS tcpcal_cli)
target_include_directories(tcpcal_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli
  PUBLIC tcpcal::cli_commands tcpcal::io tcpcal::engine tcpcal::proto
         tcpcal::controllers absl::strings absl::str_format absl::time
)

# The commands that talk to tcpcal-server: solve --server, tools, models.
add_library(tcpcal_cli_remote
  remote.cc
)
add_library(tcpcal::cli_remote ALIAS tcpcal_cli_remote)
target_include_directories(tcpcal_cli_remote PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli_remote
  PUBLIC tcpcal::cli tcpcal::client absl::strings absl::str_format absl::time
)

# The tcpcal command (cli/helpers.h): tcpcal answers help and bad usage and
# hands the rest to tcpcal-solve (local solves, no gRPC) or tcpcal-remote
# (the commands that talk to tcpcal-server). --as-needed: load no library a
# binary does not use.
add_executable(tcpcal tcpcal_main.cc)
target_link_libraries(tcpcal PRIVATE tcpcal::cli_commands)
add_executable(tcpcal_solve tcpcal_solve_main.cc)
set_target_properties(tcpcal_solve PROPERTIES OUTPUT_NAME tcpcal-solve)
target_link_libraries(tcpcal_solve PRIVATE tcpcal::cli glog::glog)
add_executable(tcpcal_remote tcpcal_remote_main.cc)
set_target_properties(tcpcal_remote PROPERTIES OUTPUT_NAME tcpcal-remote)
target_link_libraries(tcpcal_remote PRIVATE tcpcal::cli_remote glog::glog)
foreach(binary tcpcal tcpcal_solve tcpcal_remote)
  target_link_options(${binary} PRIVATE LINKER:--as-needed)
endforeach()
# tcpcal itself links no C++ library but the standard one: linked in, it
# starts without loading or relocating libstdc++ (tcpcal help: 7.6 -> 5.1 ms
# of CPU, perf stat on a busy machine). Not for the helpers: their shared
# libraries use libstdc++.so.
target_link_options(tcpcal PRIVATE -static-libstdc++ -static-libgcc)
# tcpcal-solve with the static archives of its system libraries where
# Debian ships them: it starts in about half the time (link_static.sh says
# why and how).
option(TCPCAL_STATIC_SOLVE
  "Link tcpcal-solve against the static archives of absl, protobuf, glog, ... (faster start)"
  ON)
if(TCPCAL_STATIC_SOLVE)
  set_property(TARGET tcpcal_solve PROPERTY RULE_LAUNCH_LINK
    "/bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/link_static.sh")
endif()
# Building tcpcal builds the whole command.
add_dependencies(tcpcal tcpcal_solve tcpcal_remote)
install(TARGETS tcpcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS tcpcal_solve tcpcal_remote
        RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/tcpcal)
