#pragma once
// The real-time runtime (docs/live.md): sources push measurements from their own threads; the
// estimator runs in its thread, the map in another; the IMU-rate pose is computed in the IMU
// source's thread when a sample arrives (imu_predictor.h).
//
// Queue policies:
//   IMU     never dropped: its queue holds `imu_queue` samples (minutes); overflowing it means
//           the estimator has stalled, and the runtime stops (stalled() says so).
//   frames, scans  bounded (`frame_queue`, `scan_queue`); a push onto a full queue drops the
//           oldest waiting one. One that would start more than `max_lag_ms` after its arrival is
//           dropped when the estimator reaches it. Each drop is counted.
//   map     bounded (`map_queue`); work that finds it full is dropped and counted. The map never
//           delays the estimator.
//   pressure, DVL  (the navigation sensors) small bounded queues (`pressure_queue`,
//           `dvl_queue`, the oldest dropped); a sample behind the merge is dropped and counted.
//           The pressure is never waited for (a low-latency stream). A live DVL is (expect()):
//           its report comes a ping's processing (0.1-0.2 s) after the time it is stamped at,
//           so the merge waits up to `dvl_max_wait_ms` for it, and a frame or scan may wait that
//           long on top of max_lag_ms. The IMU-rate pose never waits (it is the IMU thread's).
// Silence: a camera, sonar or DVL that has delivered nothing for `source_timeout_ms` of IMU time is
// reported (SensorSilent, then SensorResumed) and not waited for while silent.
// Merge: the estimator takes the earliest waiting measurement once every other expected source
// has delivered data at or after its time, or after it waited `max_wait_ms`; a measurement older
// than one already processed (a sensor later than max_wait_ms) is dropped and counted.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "viso/core/events.h"
#include "viso/core/timing.h"
#include "viso/estimator/live_params.h"
#include "viso/estimator/system.h"
#include "viso/live/imu_predictor.h"
#include "viso/live/recorder.h"

namespace viso::live {

struct RuntimeCounts {
  uint64_t imu_in = 0, frames_in = 0, scans_in = 0, pressure_in = 0, dvl_in = 0;  // pushed by the sources
  uint64_t imu_fed = 0, frames_fed = 0, scans_fed = 0, pressure_fed = 0, dvl_fed = 0;
  uint64_t pressure_dropped = 0, dvl_dropped = 0;                          // onto a full queue, or behind the merge
  uint64_t frames_dropped_queue = 0, scans_dropped_queue = 0;              // pushed onto a full queue
  uint64_t frames_dropped_lag = 0, scans_dropped_lag = 0;                  // over max_lag_ms
  uint64_t frames_dropped_late = 0, scans_dropped_late = 0, imu_late = 0;  // behind the merge
  uint64_t imu_poses = 0;                                                  // IMU-rate poses computed
  uint64_t map_done = 0, map_dropped = 0;
};

class Runtime {
 public:
  // The IMU-rate pose with its sample's arrival time [steady clock, ns].
  using PoseCallback = std::function<void(const filter::PoseOutput& pose, int64_t arrival_ns)>;

  Runtime(System& system, const RuntimeParams& params);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  // Before start(): the sources the merge waits for, and the pose callback (IMU thread).
  void expect(Sensor s);
  void set_pose_callback(PoseCallback cb) { pose_cb_ = std::move(cb); }
  // Everything pushed is also handed to it, before any queue policy (`viso live --record`).
  void set_recorder(Recorder* recorder) { recorder_ = recorder; }
  // The runtime's own events (SensorSilent, SensorResumed), from the estimator thread.
  void set_event_callback(std::function<void(const Event&)> cb) { event_cb_ = std::move(cb); }
  void start();

  // From the sources' threads.
  void push_imu(const ImuSample& s);
  void push_frame(StereoFrame f);
  void push_scan(SonarScan s);
  void push_pressure(const PressureSample& p);
  void push_dvl(const DvlSample& d);
  void source_done(Sensor s);  // the merge stops waiting for it

  // Processes what is queued, then stops the threads (also done by the destructor).
  void finish();
  bool stalled() const { return stalled_; }
  RuntimeCounts counts() const;
  const TimingStats& estimator_ms() const { return estimator_ms_; }  // per frame or scan
  const TimingStats& map_ms() const { return map_ms_; }
  // Runs fn on the System's mapper between two of the map thread's insertions (to read or save
  // the map while it grows); false, fn not run, when the System builds no map.
  bool with_mapper(const std::function<void(map::Mapper&)>& fn);

  static int64_t now_ns();

 private:
  template <class T>
  struct Item {
    T m;
    int64_t arrival_ns;
  };
  enum Src { kImu = 0, kFrame = 1, kScan = 2, kPressure = 3, kDvl = 4, kSources = 5 };
  // A frame or a scan onto its bounded queue (the oldest dropped when full).
  template <class T>
  void push_bounded(std::deque<Item<T>>& q, T m, int cap, int src, uint64_t* in, uint64_t* dropped);
  void estimator_loop();
  void map_loop();
  void publish_state();
  // Silence of the frame and scan sources at IMU time t (under the lock): the events to emit.
  std::vector<Event> check_silence(TimeNs t);

  System& sys_;
  RuntimeParams p_;
  ImuPosePredictor predictor_;
  PoseCallback pose_cb_;
  Recorder* recorder_ = nullptr;
  std::function<void(const Event&)> event_cb_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item<ImuSample>> imu_;
  std::deque<Item<StereoFrame>> frames_;
  std::deque<Item<SonarScan>> scans_;
  std::deque<Item<PressureSample>> pressure_;
  std::deque<Item<DvlSample>> dvl_;
  bool expected_[kSources] = {};  // the pressure is never waited for
  bool done_[kSources] = {};
  TimeNs latest_t_[kSources] = {-1, -1, -1, -1, -1};
  bool silent_[kSources] = {};
  TimeNs silent_since_[kSources] = {};  // the last data before a silence
  TimeNs first_imu_fed_t_ = -1;
  bool stop_ = false, finishing_ = false;
  std::atomic<bool> stalled_{false};
  RuntimeCounts counts_;

  std::mutex map_mutex_;
  std::mutex mapper_mutex_;  // held while the mapper is used (map thread, with_mapper)
  std::condition_variable map_cv_;
  std::deque<MapWork> map_work_;
  bool map_stop_ = false;

  TimeNs last_fed_t_ = -1;
  bool was_initialized_ = false;
  long long zupts_seen_ = 0;
  TimingStats estimator_ms_, map_ms_;
  std::thread estimator_, map_;
};

}  // namespace viso::live
