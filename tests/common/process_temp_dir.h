#pragma once
// A folder of this test process's own under the system temp folder: ctest -j runs the cases of one
// test binary in parallel processes, so fixed names there would be written by one case while
// another reads or removes them.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace viso_test {

inline std::filesystem::path process_temp_dir() {
  const auto d = std::filesystem::temp_directory_path() / ("viso_test_" + std::to_string(static_cast<long long>(::getpid())));
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace viso_test
