#pragma once
// A short history of timestamped poses (e.g. T_WC from the VIO at camera rate) and the pose at
// any time inside it: geodesic interpolation (core's interpolate) between the bracketing poses,
// refused across gaps larger than max_gap (tracking lost).
#include <deque>
#include <optional>

#include "viso/core/geometry.h"
#include "viso/core/time.h"

namespace viso::calib {

class PoseBuffer {
 public:
  PoseBuffer(TimeNs max_gap_ns, TimeNs keep_ns) : max_gap_ns_(max_gap_ns), keep_ns_(keep_ns) {}

  // Appends; a time not after the last one is ignored (returns false).
  bool add(TimeNs t_ns, const Pose& T);
  // Pose at t_ns, or nullopt when t is outside the buffer or falls in a gap.
  std::optional<Pose> at(TimeNs t_ns) const;
  bool empty() const { return poses_.empty(); }
  TimeNs newest_ns() const { return poses_.empty() ? -1 : poses_.back().first; }
  TimeNs oldest_ns() const { return poses_.empty() ? -1 : poses_.front().first; }
  void clear() { poses_.clear(); }

 private:
  TimeNs max_gap_ns_, keep_ns_;
  std::deque<std::pair<TimeNs, Pose>> poses_;
};

}  // namespace viso::calib
