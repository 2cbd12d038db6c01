#pragma once
// Temp folders of this test process's own: ctest -j runs the cases of one test binary in parallel
// processes, so fixed names under the system temp folder would be written by one case while
// another reads or removes them.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace viso_test {

// <temp>/viso_test_<pid>, created; removed with everything in it when the process exits (the
// integration cases leave gigabytes of sequences there), unless VISO_KEEP_TEST_DIRS is set.
inline std::filesystem::path process_temp_dir() {
  struct Removed {
    std::filesystem::path dir;
    pid_t pid;
    ~Removed() {
      std::error_code ec;
      if (::getpid() == pid && !std::getenv("VISO_KEEP_TEST_DIRS")) std::filesystem::remove_all(dir, ec);
    }
  };
  static const Removed removed{
      std::filesystem::temp_directory_path() / ("viso_test_" + std::to_string(static_cast<long long>(::getpid()))),
      ::getpid()};
  std::filesystem::create_directories(removed.dir);
  return removed.dir;
}

// A fresh, empty sub-folder of process_temp_dir(), removed with everything in it when it goes out of scope.
struct ScopedTempDir {
  std::string dir;
  explicit ScopedTempDir(const std::string& name) : dir((process_temp_dir() / name).string()) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~ScopedTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;
};

}  // namespace viso_test
