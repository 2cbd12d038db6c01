#pragma once
// printf-style formatting into a std::string, for the reasons and notes the libraries return.
#include <cstdio>
#include <string>

namespace viso {

template <class... Args>
std::string strprintf(const char* format, Args... args) {
  const int n = std::snprintf(nullptr, 0, format, args...);
  if (n <= 0) return {};
  std::string out(static_cast<size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, format, args...);
  return out;
}

}  // namespace viso
