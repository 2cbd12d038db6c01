#pragma once
// The one interface every updater implements (visual MSCKF, sonar; later depth or DVL),
// so the System only routes: IMU -> Filter::feed_imu; any other measurement M -> the
// UpdaterFor<M> registered for it -> process(filter, m). An updater owns its measurement model
// only; all state and covariance changes go through Filter (which forwards to State).
//
// Life cycle:
//   attach(filter)      once, after the filter is initialised: add own blocks (extrinsic, time
//                       offset, ...) with Filter::add_block.
//   process(filter, m)  per measurement: typically
//                         clone = filter.augment_clone(m.t_ns, "group", td_block)
//                         ... build LinearSystem(s) over clone / extrinsic / imu blocks ...
//                         filter.update(ls, chi2_limit)
//                         filter.marginalize(old_clone)
#include <string>

#include "viso/filter/state.h"

namespace viso::filter {

class Filter;

struct UpdaterStats {
  long long measurements = 0;  // process() calls
  long long updates = 0;       // EKF updates applied
  long long rows = 0;          // measurement rows used (after projection / compression)
  long long gated_out = 0;     // measurements (features, points) rejected by chi2
  long long failed = 0;        // measurements that could not be linearised (e.g. triangulation)
  long long no_parallax = 0;   // features not triangulated for lack of parallax (not in failed)
};

class Updater {
 public:
  virtual ~Updater() = default;
  virtual std::string name() const = 0;
  virtual void attach(Filter& filter) {}
  const UpdaterStats& stats() const { return stats_; }

 protected:
  UpdaterStats stats_;
};

template <class Measurement>
class UpdaterFor : public Updater {
 public:
  // Returns the result of the last EKF update it made (applied = false when none).
  virtual UpdateResult process(Filter& filter, const Measurement& m) = 0;
};

}  // namespace viso::filter
