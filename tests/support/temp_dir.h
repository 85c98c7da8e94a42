// A temporary folder for a test's (or a benchmark's) files.
#ifndef TCPCAL_TESTS_SUPPORT_TEMP_DIR_H_
#define TCPCAL_TESTS_SUPPORT_TEMP_DIR_H_

#include <filesystem>
#include <string>

namespace tcpcal {
namespace testing {

// A fresh, empty folder TMP/PREFIX-XXXXXX (TMP: the system temporary
// directory, $TMPDIR or /tmp; XXXXXX: mkdtemp's random suffix), so unique per
// process and call. Removed with everything in it when the object goes,
// unless Keep() was called (e.g. by a failed test, for a look at its files);
// then its path is printed on stderr.
class ScopedTempDir {
 public:
  // prefix: readable, e.g. "tcpcal-server-test-late"; any character but
  // [A-Za-z0-9._-] becomes '_'.
  explicit ScopedTempDir(const std::string& prefix);
  ~ScopedTempDir();
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;

  // False when the folder could not be made; error() then says why.
  bool ok() const { return !path_.empty(); }
  const std::string& error() const { return error_; }

  // The folder (absolute); empty when !ok().
  const std::filesystem::path& path() const { return path_; }

  // Leaves the folder in place when the object goes.
  void Keep() { keep_ = true; }

 private:
  std::filesystem::path path_;
  std::string error_;
  bool keep_ = false;
};

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_TEMP_DIR_H_
