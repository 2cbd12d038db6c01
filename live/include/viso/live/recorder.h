#pragma once
// `viso live --record DIR`: everything a live run receives, written as a sequence folder that
// `viso run` reads back (docs/data_formats.md): imu0, depth0 and dvl0 rows, cam0/cam1 PNGs, sonar0 PCDs
// (the scans as decoded from their packets), each sensor's sensor.yaml from the rig.
//
// The sources call it from their threads and never wait on the disk: rows and images go onto a
// queue that one writer thread empties. IMU, pressure and DVL rows are never dropped (a few bytes
// each); a frame or a scan that finds more than `max_queued_bytes` waiting is dropped and
// counted, and the counts go into the run's report.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <variant>

#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/live/mavlink_input.h"

namespace viso::live {

struct RecorderCounts {
  uint64_t imu = 0, pressure = 0, dvl = 0, frames = 0, scans = 0;  // written
  uint64_t frames_dropped = 0, scans_dropped = 0;                  // the queue was full
  uint64_t write_errors = 0;
};

class Recorder {
 public:
  // Creates DIR/mav0/... with each sensor's sensor.yaml: copied unchanged from rig_dir (the
  // replayed sequence or the --rig folder: <rig_dir>[/mav0]/<sensor>/sensor.yaml) where it is
  // there, else written from `rig`. InputError when DIR cannot be written or already holds a
  // recording.
  Recorder(const std::string& dir, const RigCalibration& rig, const std::string& rig_dir, bool cameras, bool sonar,
           bool pressure, bool dvl, std::size_t max_queued_bytes = std::size_t{512} << 20);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void imu(const ImuSample& s);
  void pressure(const PressureSample& s);
  void dvl(const DvlSample& s);
  void frame(const StereoFrame& f);
  void scan(const SonarScan& s);

  // Writes what is queued and closes the files.
  void finish();
  RecorderCounts counts() const;
  // The first write error (a full disk), empty while there is none.
  std::string error() const;

 private:
  using Work = std::variant<ImuSample, PressureSample, DvlSample, StereoFrame, SonarScan>;
  void push(Work w, std::size_t bytes);
  void writer_loop();
  void write(const Work& w);

  std::string mav_;
  bool cameras_, sonar_, pressure_, dvl_;
  std::size_t max_bytes_;
  std::ofstream imu_csv_, depth_csv_, dvl_csv_, cam_csv_[2], sonar_csv_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::pair<Work, std::size_t>> queue_;
  std::size_t queued_bytes_ = 0;
  bool stop_ = false;
  RecorderCounts counts_;
  std::string error_;
  std::thread writer_;
};

}  // namespace viso::live
