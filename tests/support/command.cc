#include "tests/support/command.h"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace testing {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

CommandRun RunCommand(const std::string& program, const std::string& args) {
  CommandRun run;
  const ScopedTempDir tmp("tcpcal-command");
  if (!tmp.ok()) {
    run.err = tmp.error();
    return run;
  }
  const fs::path& dir = tmp.path();
  const std::string command = "'" + program + "' " + args + " >'" +
                              (dir / "out").string() + "' 2>'" +
                              (dir / "err").string() + "' </dev/null";
  const int status = std::system(command.c_str());
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.out = ReadFile(dir / "out");
  run.err = ReadFile(dir / "err");
  return run;
}

}  // namespace testing
}  // namespace tcpcal
