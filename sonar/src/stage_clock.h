#pragma once
// CPU time of the calling thread in ms (CLOCK_THREAD_CPUTIME_ID): stage timings that do not
// count time the thread waited for a shared core.
#include <ctime>

namespace viso::sonar::detail {

inline double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace viso::sonar::detail
