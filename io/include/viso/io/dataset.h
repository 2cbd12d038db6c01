#pragma once
// Sequence folders in the EuRoC / ASL layout extended with a sonar (docs/data_formats.md).
//
// DatasetReader streams IMU samples, stereo frames and sonar scans one at a time in timestamp
// order across all sensors (a k-way merge). Only the small per-sensor indexes are held in memory;
// images and scans are loaded when their measurement is returned (stereo pairs optionally a few
// frames ahead on worker threads: DatasetReaderOptions::decode_ahead_frames, decode_threads).
//
// Bad input policy (each case is tested):
//  - missing mav0/imu0 or its sensor.yaml, a missing required key, a malformed sensor.yaml: stop
//    (InputError naming file and key);
//  - a malformed or truncated CSV row, NaN/Inf value, a timestamp that repeats or goes backwards:
//    the row is skipped, counted, and reported as an event (DataSkipped) with file:line;
//  - a data.csv row whose image or scan file is missing or unreadable: skipped, counted, reported.
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/events.h"
#include "viso/core/messages.h"

namespace viso {

// A file reader's message about a row it skipped ("file:line: why").
using WarnFn = std::function<void(const std::string&)>;
// The dataset reader's typed events (DataSkipped, DataGap, DataNote; the sensor from the path).
using EventFn = std::function<void(const Event&)>;

// One row of a camera or sonar data.csv: timestamp and file name (relative to data/).
struct FileRow {
  TimeNs t_ns = 0;
  std::string file;
};

// Reads a "#timestamp [ns],filename" index. Bad rows are skipped and reported.
std::vector<FileRow> read_file_index(const std::string& csv_path, const WarnFn& warn, int* skipped);

// Reads an EuRoC ground-truth CSV (timestamp, p, q wxyz, v, bg, ba; the last 9 columns optional).
std::vector<GroundTruthState> read_groundtruth_csv(const std::string& path, const WarnFn& warn, int* skipped);
void write_groundtruth_csv(const std::string& path, const std::vector<GroundTruthState>& states);

// Loads all scans of a native sonar recording (e.g. a Sonar 3D-15 .sonar file); provided by the
// sonar library so that io does not depend on protobuf.
using SonarRecordingLoader = std::function<std::vector<SonarScan>(const std::string& path, const WarnFn& warn)>;

struct DatasetReaderOptions {
  bool use_imu = true;
  bool use_cameras = true;
  bool use_sonar = true;
  // depth0 (a pressure sensor) as PressureSample measurements and dvl0 (a DVL) as DvlSample. Off
  // by default: a run uses them only when asked (run.use_depth, run.use_dvl).
  bool use_depth = false;
  bool use_dvl = false;
  bool load_images = true;   // false: StereoFrame carries paths only
  bool grey_images = false;  // 8-bit colour images converted to grey (bgr_to_grey) when read
  bool grey_copies = false;  // colour images kept, with grey copies in left_grey / right_grey
  // Stereo pairs decoded ahead of next() on worker threads (0: decoded in next()). Decoding
  // PNGs costs more than the estimator on colour sequences; ahead, it overlaps with it. The
  // measurements, warnings and counts are the same either way.
  int decode_ahead_frames = 0;
  int decode_threads = 1;                       // worker threads decoding ahead (pairs are decoded in parallel)
  SonarRecordingLoader sonar_recording_loader;  // for sonar0/*.sonar files
};

struct SensorCounts {
  long long rows = 0;     // rows in the index
  long long emitted = 0;  // measurements returned
  long long skipped = 0;  // rows skipped (bad row, missing file, order)
};

class DatasetReader {
 public:
  DatasetReader(const std::string& seq_dir, DatasetReaderOptions options = {}, EventFn on_event = {});
  ~DatasetReader();
  DatasetReader(const DatasetReader&) = delete;
  DatasetReader& operator=(const DatasetReader&) = delete;

  const RigCalibration& rig() const { return rig_; }
  bool has_stereo() const { return rig_.cam0.has_value() && rig_.cam1.has_value(); }
  bool has_camera() const { return rig_.cam0.has_value(); }
  bool has_sonar() const { return rig_.sonar0.has_value(); }
  bool has_depth() const { return rig_.depth0.has_value(); }
  bool has_dvl() const { return rig_.dvl0.has_value(); }
  const std::string& path() const { return dir_; }

  // Next measurement in timestamp order (IMU before camera before sonar before depth before DVL
  // on equal times).
  bool next(Measurement* m);

  // Ground truth of the body frame, when the folder has it (loaded whole: it is small).
  const std::vector<GroundTruthState>& ground_truth() const { return ground_truth_; }
  // Timestamps of each sensor's index (cam0, cam1, sonar0) and the IMU, for `viso info`.
  const std::vector<FileRow>& cam0_index() const { return cam0_rows_; }
  const std::vector<FileRow>& sonar_index() const { return sonar_rows_; }
  // depth0's samples (read whole at opening when use_depth: a 100 Hz hour is 9 MB).
  const std::vector<PressureSample>& depth_samples() const { return depth_; }
  // dvl0's pings (read whole at opening when use_dvl: a 10 Hz hour is 5 MB).
  const std::vector<DvlSample>& dvl_samples() const { return dvl_; }

  const std::map<std::string, SensorCounts>& counts() const { return counts_; }

 private:
  struct ImuStream;
  class Decoder;
  struct StereoPaths {
    std::string left, right;     // right is empty without cam1
    bool right_missing = false;  // cam1 has no image with the same timestamp
  };
  StereoPaths stereo_paths(size_t cam0_row) const;
  bool next_stereo(StereoFrame* f);
  bool next_sonar(SonarScan* s);

  std::string dir_;
  DatasetReaderOptions opt_;
  EventFn on_event_;
  WarnFn warn_;  // the file readers' messages, as DataSkipped events
  RigCalibration rig_;
  std::unique_ptr<ImuStream> imu_;
  std::vector<FileRow> cam0_rows_, cam1_rows_, sonar_rows_;
  std::vector<SonarScan> sonar_recorded_;  // scans from native recordings
  std::vector<PressureSample> depth_;
  std::vector<DvlSample> dvl_;
  size_t cam_i_ = 0, sonar_i_ = 0, depth_i_ = 0, dvl_i_ = 0;
  std::vector<GroundTruthState> ground_truth_;
  std::map<std::string, SensorCounts> counts_;
  std::unique_ptr<Decoder> decoder_;  // started on the first stereo frame; joined by ~DatasetReader
};

// dvl0/data.csv's header line and one row (9 significant digits), for every writer of the file.
const char* dvl_csv_header();
void write_dvl_row(std::ostream& out, const DvlSample& s);

// Writes a sequence folder (used by the simulator). Files are streamed as they are added.
class DatasetWriter {
 public:
  explicit DatasetWriter(const std::string& seq_dir);
  ~DatasetWriter();
  void write_sensor(const SensorInfo& info);  // creates mav0/<name>/sensor.yaml
  void add_imu(const ImuSample& s);
  // Images must be 8-bit grey or BGR; written as <t_ns>.png in cam0/data and cam1/data.
  void add_stereo(TimeNs t_ns, const cv::Mat& left, const cv::Mat& right);
  void add_sonar(const SonarScan& scan);       // <t_ns>.pcd
  void add_pressure(const PressureSample& s);  // depth0/data.csv
  void add_dvl(const DvlSample& s);            // dvl0/data.csv
  void add_groundtruth(const GroundTruthState& s);
  void close();  // flushes all CSVs; called by the destructor too
  const std::string& path() const { return dir_; }

 private:
  std::string dir_;
  struct Files;
  std::unique_ptr<Files> f_;
};

}  // namespace viso
