#pragma once
// Time inside VISO-F: int64 nanoseconds since the sequence's epoch (EuRoC timestamps are
// Unix-epoch nanoseconds). Seconds appear only in file formats that require them (TUM).
#include <cmath>
#include <cstdint>

namespace viso {

using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSec = 1000000000LL;

inline double ns_to_sec(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

// Rounds to the nearest nanosecond (TUM files hold seconds with 9 or fewer decimals).
inline TimeNs sec_to_ns(double t_s) { return static_cast<TimeNs>(std::llround(t_s * 1e9)); }

}  // namespace viso
