#pragma once
// The whole content of a file, byte for byte (empty if it cannot be read).
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace viso_test {

inline std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace viso_test
