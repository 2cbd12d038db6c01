#include "viso/live/runtime.h"

#include <chrono>

namespace viso::live {
namespace {
constexpr int64_t kMs = 1'000'000;
}

int64_t Runtime::now_ns() { return steady_now_ns(); }

Runtime::Runtime(System& system, const RuntimeParams& params)
    : sys_(system), p_(params), predictor_(system.filter().imu_noise(), system.filter().gravity_W()) {
  if (sys_.mapper()) {
    sys_.set_map_sink([this](MapWork&& w) {
      std::lock_guard<std::mutex> l(map_mutex_);
      if (static_cast<int>(map_work_.size()) >= std::max(1, p_.map_queue)) {
        std::lock_guard<std::mutex> c(mutex_);
        ++counts_.map_dropped;
        return;
      }
      map_work_.push_back(std::move(w));
      map_cv_.notify_one();
    });
  }
}

Runtime::~Runtime() { finish(); }

void Runtime::expect(Sensor s) {
  std::lock_guard<std::mutex> l(mutex_);
  if (s == Sensor::Imu) expected_[kImu] = true;
  if (s == Sensor::Stereo || s == Sensor::Cam0) expected_[kFrame] = true;
  if (s == Sensor::Sonar) expected_[kScan] = true;
  if (s == Sensor::Dvl) expected_[kDvl] = true;
}

void Runtime::start() {
  estimator_ = std::thread([this] { estimator_loop(); });
  if (sys_.mapper()) map_ = std::thread([this] { map_loop(); });
}

void Runtime::push_imu(const ImuSample& s) {
  const int64_t arrival = now_ns();
  // The fast path first: the pose leaves before the sample is even queued for the estimator.
  const std::optional<filter::PoseOutput> pose = predictor_.on_imu(s);
  if (pose && pose_cb_) pose_cb_(*pose, arrival);
  if (recorder_) recorder_->imu(s);
  std::lock_guard<std::mutex> l(mutex_);
  ++counts_.imu_in;
  if (pose) ++counts_.imu_poses;
  if (static_cast<int>(imu_.size()) >= p_.imu_queue) {
    stalled_ = true;  // the estimator fell minutes behind: stop rather than drop IMU
    stop_ = true;
    cv_.notify_all();
    return;
  }
  imu_.push_back({s, arrival});
  latest_t_[kImu] = std::max(latest_t_[kImu], s.t_ns);
  cv_.notify_one();
}

template <class T>
void Runtime::push_bounded(std::deque<Item<T>>& q, T m, int cap, int src, uint64_t* in, uint64_t* dropped) {
  const int64_t arrival = now_ns();
  std::lock_guard<std::mutex> l(mutex_);
  ++*in;
  if (static_cast<int>(q.size()) >= std::max(1, cap)) {
    q.pop_front();
    ++*dropped;
  }
  latest_t_[src] = std::max(latest_t_[src], m.t_ns);
  q.push_back({std::move(m), arrival});
  cv_.notify_one();
}

void Runtime::push_frame(StereoFrame f) {
  if (recorder_) recorder_->frame(f);
  push_bounded(frames_, std::move(f), p_.frame_queue, kFrame, &counts_.frames_in, &counts_.frames_dropped_queue);
}

void Runtime::push_scan(SonarScan s) {
  if (recorder_) recorder_->scan(s);
  push_bounded(scans_, std::move(s), p_.scan_queue, kScan, &counts_.scans_in, &counts_.scans_dropped_queue);
}

void Runtime::push_pressure(const PressureSample& p) {
  if (recorder_) recorder_->pressure(p);
  push_bounded(pressure_, p, p_.pressure_queue, kPressure, &counts_.pressure_in, &counts_.pressure_dropped);
}

void Runtime::push_dvl(const DvlSample& d) {
  if (recorder_) recorder_->dvl(d);
  push_bounded(dvl_, d, p_.dvl_queue, kDvl, &counts_.dvl_in, &counts_.dvl_dropped);
}

void Runtime::source_done(Sensor s) {
  std::lock_guard<std::mutex> l(mutex_);
  if (s == Sensor::Imu) done_[kImu] = true;
  if (s == Sensor::Stereo || s == Sensor::Cam0) done_[kFrame] = true;
  if (s == Sensor::Sonar) done_[kScan] = true;
  if (s == Sensor::Dvl) done_[kDvl] = true;
  cv_.notify_all();
}

void Runtime::finish() {
  {
    std::lock_guard<std::mutex> l(mutex_);
    finishing_ = true;
    for (bool& d : done_) d = true;
    cv_.notify_all();
  }
  if (estimator_.joinable()) estimator_.join();
  {
    std::lock_guard<std::mutex> l(map_mutex_);
    map_stop_ = true;
    map_cv_.notify_all();
  }
  if (map_.joinable()) map_.join();
}

RuntimeCounts Runtime::counts() const {
  std::lock_guard<std::mutex> l(mutex_);
  return counts_;
}

void Runtime::publish_state() {
  if (sys_.initialized()) predictor_.publish(StateSnapshot::of(sys_.filter()));
}

void Runtime::estimator_loop() {
  std::unique_lock<std::mutex> l(mutex_);
  for (;;) {
    if (stop_) return;
    // The earliest waiting measurement.
    int src = -1;
    TimeNs t = 0;
    int64_t arrival = 0;
    auto consider = [&](int k, const auto& q) {
      if (!q.empty() && (src < 0 || q.front().m.t_ns < t))
        src = k, t = q.front().m.t_ns, arrival = q.front().arrival_ns;
    };
    consider(kImu, imu_);
    consider(kFrame, frames_);
    consider(kScan, scans_);
    consider(kPressure, pressure_);
    consider(kDvl, dvl_);
    if (src < 0) {
      if (finishing_) return;
      cv_.wait(l);
      continue;
    }
    // Released when every other expected source that is still running has passed its time, or
    // when the wait for the ones that have not ran out (dvl_max_wait_ms for the DVL, whose reports
    // come a ping's processing after their time; max_wait_ms for the others).
    int64_t due = -1;
    for (int k = 0; k < kSources; ++k)
      if (k != src && expected_[k] && !done_[k] && !silent_[k] && latest_t_[k] < t) {
        const int64_t due_k = arrival + static_cast<int64_t>((k == kDvl ? p_.dvl_max_wait_ms : p_.max_wait_ms) * kMs);
        due = std::max(due, due_k);
      }
    if (due >= 0 && now_ns() < due) {
      cv_.wait_for(l, std::chrono::nanoseconds(due - now_ns()));
      continue;
    }
    const bool late = t < last_fed_t_;
    if (src == kImu) {
      const ImuSample s = imu_.front().m;
      imu_.pop_front();
      if (late) {
        ++counts_.imu_late;
        continue;
      }
      last_fed_t_ = t;
      ++counts_.imu_fed;
      const std::vector<Event> events = check_silence(t);
      l.unlock();
      if (event_cb_)
        for (const Event& e : events) event_cb_(e);
      sys_.feed(s);
      // An initialisation or a zero-velocity update changed the state.
      const bool init_now = sys_.initialized() && !was_initialized_;
      if (init_now || sys_.counts().zupts != zupts_seen_) publish_state();
      was_initialized_ = sys_.initialized();
      zupts_seen_ = sys_.counts().zupts;
      l.lock();
      continue;
    }
    if (src == kPressure || src == kDvl) {
      // A navigation sample: the state is published when it updated it, or when the DVL started
      // the filter (a moving start).
      const bool pressure = src == kPressure;
      Measurement m;
      if (pressure) {
        m = pressure_.front().m;
        pressure_.pop_front();
      } else {
        m = dvl_.front().m;
        dvl_.pop_front();
      }
      if (late) {
        ++(pressure ? counts_.pressure_dropped : counts_.dvl_dropped);
        continue;
      }
      last_fed_t_ = t;
      ++(pressure ? counts_.pressure_fed : counts_.dvl_fed);
      l.unlock();
      const auto updates = [&] { return pressure ? sys_.counts().depth_updates : sys_.counts().dvl_updates; };
      const long long before = updates();
      sys_.feed(m);
      if (updates() != before || (sys_.initialized() && !was_initialized_)) publish_state();
      was_initialized_ = sys_.initialized();
      l.lock();
      continue;
    }
    const bool frame = src == kFrame;
    // The time a frame or scan may wait for the DVL is not lag.
    const double lag_ms = p_.max_lag_ms + (expected_[kDvl] && !done_[kDvl] ? p_.dvl_max_wait_ms : 0.0);
    const bool lagging = now_ns() - arrival > static_cast<int64_t>(lag_ms * kMs);
    Measurement m;
    if (frame) {
      m = std::move(frames_.front().m);
      frames_.pop_front();
    } else {
      m = std::move(scans_.front().m);
      scans_.pop_front();
    }
    if (late || lagging) {
      uint64_t& c = frame ? (late ? counts_.frames_dropped_late : counts_.frames_dropped_lag)
                          : (late ? counts_.scans_dropped_late : counts_.scans_dropped_lag);
      ++c;
      continue;
    }
    last_fed_t_ = t;
    ++(frame ? counts_.frames_fed : counts_.scans_fed);
    l.unlock();
    {
      ScopedTimer timer(&estimator_ms_);
      sys_.feed(m);
    }
    publish_state();
    was_initialized_ = sys_.initialized();
    l.lock();
  }
}

std::vector<Event> Runtime::check_silence(TimeNs t) {
  std::vector<Event> out;
  if (first_imu_fed_t_ < 0) first_imu_fed_t_ = t;
  const TimeNs timeout = static_cast<TimeNs>(p_.source_timeout_ms * kMs);
  for (int k : {kFrame, kScan, kDvl}) {
    if (!expected_[k] || done_[k]) continue;
    const TimeNs last = latest_t_[k] >= 0 ? latest_t_[k] : first_imu_fed_t_;
    const double quiet_s = ns_to_sec(t - last);
    const Sensor s = k == kFrame ? Sensor::Stereo : k == kScan ? Sensor::Sonar : Sensor::Dvl;
    if (!silent_[k] && t - last > timeout) {
      silent_[k] = true;
      out.push_back(make_event(t, EventKind::SensorSilent, s, {quiet_s}));
    } else if (silent_[k] && t - last <= timeout) {
      silent_[k] = false;
      out.push_back(make_event(last, EventKind::SensorResumed, s, {ns_to_sec(last - silent_since_[k])}));
    }
    if (!silent_[k]) silent_since_[k] = last;
  }
  return out;
}

void Runtime::map_loop() {
  map::Mapper* mapper = sys_.mapper();
  std::unique_lock<std::mutex> l(map_mutex_);
  for (;;) {
    map_cv_.wait(l, [this] { return map_stop_ || !map_work_.empty(); });
    if (map_work_.empty()) return;  // stopping, and everything is done
    MapWork w = std::move(map_work_.front());
    map_work_.pop_front();
    l.unlock();
    {
      std::lock_guard<std::mutex> m(mapper_mutex_);
      ScopedTimer timer(&map_ms_);
      if (w.scan)
        mapper->add_scan(*w.scan, w.T_WS);
      else
        mapper->add_image(w.t_ns, w.image, w.T_WS);
    }
    {
      std::lock_guard<std::mutex> c(mutex_);
      ++counts_.map_done;
    }
    l.lock();
  }
}

bool Runtime::with_mapper(const std::function<void(map::Mapper&)>& fn) {
  map::Mapper* mapper = sys_.mapper();
  if (!mapper) return false;
  std::lock_guard<std::mutex> m(mapper_mutex_);
  fn(*mapper);
  return true;
}

}  // namespace viso::live
