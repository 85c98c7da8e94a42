#include "tests/support/temp_dir.h"

#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <system_error>

namespace tcpcal {
namespace testing {

namespace fs = std::filesystem;

ScopedTempDir::ScopedTempDir(const std::string& prefix) {
  std::error_code ec;
  const fs::path tmp = fs::temp_directory_path(ec);
  if (ec) {
    error_ = "no temporary directory: " + ec.message();
    return;
  }
  std::string name = prefix;
  for (char& c : name) {
    const bool plain = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                       (c >= '0' && c <= '9') || c == '.' || c == '_' ||
                       c == '-';
    if (!plain) c = '_';
  }
  std::string pattern = (tmp / (name + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) {
    error_ = "cannot create a temporary folder " + pattern + ": " +
             std::strerror(errno);
    return;
  }
  path_ = pattern;
}

ScopedTempDir::~ScopedTempDir() {
  if (path_.empty()) return;
  if (keep_) {
    std::cerr << "kept temporary folder " << path_.string() << "\n";
    return;
  }
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

}  // namespace testing
}  // namespace tcpcal
