// Running a program as a user does, for the tests of binaries.
#ifndef TCPCAL_TESTS_SUPPORT_COMMAND_H_
#define TCPCAL_TESTS_SUPPORT_COMMAND_H_

#include <filesystem>
#include <string>

namespace tcpcal {
namespace testing {

struct CommandRun {
  // The exit status, or 128 + N when killed by signal N.
  int code = -1;
  std::string out;
  std::string err;
};

// Runs `'program' args` through /bin/sh (args are shell words, quote them as
// in a shell) with stdin from /dev/null; stdout and stderr are captured
// through files in a fresh temporary folder, removed afterwards.
CommandRun RunCommand(const std::string& program, const std::string& args);

// The whole file; empty when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_COMMAND_H_
