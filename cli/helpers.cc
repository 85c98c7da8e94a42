#include "cli/helpers.h"

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

#ifndef TCPCAL_LIBEXEC_FROM_BIN
#define TCPCAL_LIBEXEC_FROM_BIN "../libexec/tcpcal"
#endif

namespace tcpcal::cli {

std::string HelperTunables(const char* inherited) {
  // A helper is a short batch process that allocates a few tens of MB (a
  // 20,000-pose log: its problem, Ceres' residual blocks, the result and
  // its JSON) and frees it at exit. By default glibc takes blocks over
  // 128 KiB from fresh mmaps, returns memory as soon as it can, and the
  // kernel faults every 4 KiB page in: 7,200 page faults for long_stream,
  // most of the CPU time of the run on a virtual machine. With the heap on
  // transparent huge pages (where the kernel offers them, madvise mode) and
  // blocks up to 32 MiB from the heap, never trimmed: 1,300 faults, the
  // run's CPU time 163 -> 77 ms (perf stat, busy 2-core VM).
  static const char* const kTunables[] = {
      "glibc.malloc.hugetlb=1",
      "glibc.malloc.mmap_threshold=33554432",
      "glibc.malloc.trim_threshold=1073741824",
  };
  std::string value = inherited == nullptr ? "" : inherited;
  for (const char* tunable : kTunables) {
    // The caller's own setting of a tunable wins.
    const std::string key = std::string(tunable, std::strchr(tunable, '='));
    const std::string padded = ":" + value;
    if (padded.find(":" + key + "=") != std::string::npos) continue;
    value += (value.empty() ? "" : ":") + std::string(tunable);
  }
  return value;
}

std::vector<std::string> HelperPaths(const std::string& name) {
  // The running binary's own file, symbolic links resolved.
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return {};
  self[n] = '\0';
  std::string dir(self);
  dir.resize(dir.rfind('/') + 1);
  return {dir + name, dir + TCPCAL_LIBEXEC_FROM_BIN + "/" + name};
}

int ExecHelper(const std::string& name, char** argv, std::ostream& err) {
  const std::vector<std::string> paths = HelperPaths(name);
  std::string tried;
  for (const std::string& path : paths) {
    if (access(path.c_str(), X_OK) != 0) {
      tried += (tried.empty() ? "" : ", ") + path;
      continue;
    }
    std::string self = path;
    argv[0] = self.data();
    const std::string tunables =
        "GLIBC_TUNABLES=" + HelperTunables(std::getenv("GLIBC_TUNABLES"));
    std::vector<char*> env;
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::strncmp(*e, "GLIBC_TUNABLES=", 15) != 0) env.push_back(*e);
    }
    env.push_back(const_cast<char*>(tunables.c_str()));
    env.push_back(nullptr);
    execve(path.c_str(), argv, env.data());
    err << "tcpcal: cannot run " << path << ": " << std::strerror(errno)
        << "\n";
    return kExitNoHelper;
  }
  err << "tcpcal: " << name << ", the part of tcpcal that runs this command, "
      << "is missing (looked for " << (tried.empty() ? "it" : tried)
      << "): reinstall tcpcal with its helpers\n";
  return kExitNoHelper;
}

}  // namespace tcpcal::cli
