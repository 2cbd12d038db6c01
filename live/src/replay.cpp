#include "viso/live/replay.h"

#include <algorithm>
#include <chrono>

#include "viso/core/errors.h"

namespace viso::live {

Replay::Replay(const std::string& seq_dir, const ReplayOptions& options, EventFn on_event) : opt_(options) {
  if (!(opt_.speed > 0.0)) throw InputError("replay: --speed must be positive");
  auto open = [&](bool imu, bool cam, bool sonar, Sensor s) {
    DatasetReaderOptions o = opt_.reader;
    o.use_imu = imu, o.use_cameras = cam, o.use_sonar = sonar;
    // The IMU's thread also replays the depth sensor and the DVL.
    o.use_depth = imu && opt_.reader.use_depth;
    o.use_dvl = imu && opt_.reader.use_dvl;
    readers_.push_back(std::make_unique<DatasetReader>(seq_dir, o, on_event));
    sensors_.push_back(s);
  };
  open(true, false, false, Sensor::Imu);
  if (opt_.use_cameras && readers_.front()->has_camera()) open(false, true, false, Sensor::Stereo);
  if (opt_.use_sonar && readers_.front()->has_sonar()) open(false, false, true, Sensor::Sonar);
}

Replay::~Replay() { join(); }

const RigCalibration& Replay::rig() const { return readers_.front()->rig(); }

std::vector<Sensor> Replay::sensors() const { return sensors_; }

void Replay::start(Runtime& rt) {
  for (size_t k = 0; k < readers_.size(); ++k)
    threads_.emplace_back([this, k, &rt] { run_source(static_cast<int>(k), rt); });
}

void Replay::join() {
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

void Replay::run_source(int k, Runtime& rt) {
  DatasetReader& reader = *readers_[static_cast<size_t>(k)];
  Measurement m;
  bool have = reader.next(&m);
  {
    // A common start: the earliest first measurement of all sensors, now on the wall clock.
    std::unique_lock<std::mutex> l(mutex_);
    if (have) t0_ns_ = t0_ns_ < 0 ? timestamp_of(m) : std::min(t0_ns_, timestamp_of(m));
    if (++ready_ == static_cast<int>(readers_.size())) {
      wall0_ns_ = Runtime::now_ns();
      cv_.notify_all();
    } else {
      cv_.wait(l, [this] { return ready_ == static_cast<int>(readers_.size()); });
    }
  }
  const TimeNs t_stop = opt_.max_seconds > 0 ? t0_ns_ + sec_to_ns(opt_.max_seconds) : -1;
  while (have) {
    const TimeNs t = timestamp_of(m);
    if (t_stop >= 0 && t > t_stop) break;
    const int64_t due = wall0_ns_ + static_cast<int64_t>(static_cast<double>(t - t0_ns_) / opt_.speed);
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)));
    if (auto* s = std::get_if<ImuSample>(&m))
      rt.push_imu(*s);
    else if (auto* f = std::get_if<StereoFrame>(&m))
      rt.push_frame(std::move(*f));
    else if (auto* c = std::get_if<SonarScan>(&m))
      rt.push_scan(std::move(*c));
    else if (auto* p = std::get_if<PressureSample>(&m))
      rt.push_pressure(*p);
    else if (auto* d = std::get_if<DvlSample>(&m))
      rt.push_dvl(*d);
    TimeNs prev = t_end_ns_.load();
    while (t > prev && !t_end_ns_.compare_exchange_weak(prev, t)) {
    }
    have = reader.next(&m);
  }
  rt.source_done(sensors_[static_cast<size_t>(k)]);
  ++finished_;
}

}  // namespace viso::live
