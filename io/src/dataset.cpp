#include "viso/io/dataset.h"

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "viso/io/csv.h"
#include "viso/io/pcd.h"
#include "viso/io/sensor_yaml.h"

namespace fs = std::filesystem;

namespace viso {
namespace {

void emit(const WarnFn& warn, const std::string& msg) {
  if (warn) warn(msg);
}

// A data event from a message that starts with the file (and line): "path:line: why".
Event data_event(EventKind kind, const std::string& msg) {
  Event e;
  e.kind = kind;
  e.detail = msg;
  const std::size_t colon = msg.find(':');
  e.sensor = sensor_of_path(msg.substr(0, colon));
  if (colon != std::string::npos) {
    long long line = 0;
    const std::size_t next = msg.find(':', colon + 1);
    if (next != std::string::npos && parse_int64(msg.substr(colon + 1, next - colon - 1), &line))
      e.values[0] = static_cast<double>(line);
  }
  return e;
}

void emit(const EventFn& on_event, EventKind kind, const std::string& msg) {
  if (on_event) on_event(data_event(kind, msg));
}

}  // namespace

std::vector<FileRow> read_file_index(const std::string& csv_path, const WarnFn& warn, int* skipped) {
  LineReader r(csv_path);
  std::vector<FileRow> rows;
  std::string line;
  int bad = 0;
  while (r.next(&line)) {
    const auto f = split_fields(line, ",");
    long long t = 0;
    if (f.size() < 2 || f[1].empty()) {
      emit(warn, r.where() + "expected 'timestamp,filename'; row skipped");
      ++bad;
      continue;
    }
    if (!parse_int64(f[0], &t)) {
      emit(warn, r.where() + "bad timestamp '" + f[0] + "'; row skipped");
      ++bad;
      continue;
    }
    if (!rows.empty() && t <= rows.back().t_ns) {
      emit(warn, r.where() + "timestamp " + f[0] + (t == rows.back().t_ns ? " repeats" : " goes backwards") +
                     "; row skipped");
      ++bad;
      continue;
    }
    rows.push_back({t, f[1]});
  }
  if (skipped) *skipped = bad;
  return rows;
}

std::vector<GroundTruthState> read_groundtruth_csv(const std::string& path, const WarnFn& warn, int* skipped) {
  LineReader r(path);
  std::vector<GroundTruthState> out;
  std::string line;
  int bad = 0;
  while (r.next(&line)) {
    const auto f = split_fields(line, ",");
    if (f.size() != 8 && f.size() < 17) {
      emit(warn, r.where() + "expected 8 or 17 columns, found " + std::to_string(f.size()) + "; row skipped");
      ++bad;
      continue;
    }
    long long t = 0;
    double v[16];
    bool ok = parse_int64(f[0], &t);
    const size_t n = std::min<size_t>(f.size() - 1, 16);
    for (size_t k = 0; ok && k < n; ++k) ok = parse_double(f[k + 1], &v[k]);
    if (!ok) {
      emit(warn, r.where() + "non-numeric, NaN or Inf value; row skipped");
      ++bad;
      continue;
    }
    if (!out.empty() && t <= out.back().t_ns) {
      emit(warn, r.where() + "timestamp does not increase; row skipped");
      ++bad;
      continue;
    }
    GroundTruthState s;
    s.t_ns = t;
    s.T_WI = Pose(quat_from_wxyz(v[3], v[4], v[5], v[6]), Vec3(v[0], v[1], v[2]));
    if (n >= 16) {
      s.v_IinW_mps = Vec3(v[7], v[8], v[9]);
      s.bias_gyro_radps = Vec3(v[10], v[11], v[12]);
      s.bias_accel_mps2 = Vec3(v[13], v[14], v[15]);
    }
    out.push_back(s);
  }
  if (skipped) *skipped = bad;
  return out;
}

void write_groundtruth_csv(const std::string& path, const std::vector<GroundTruthState>& states) {
  std::ofstream o(path);
  if (!o) throw InputError(path + ": cannot write file");
  o << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
       "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
       "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
       "b_a_RS_S_z [m s^-2]\n";
  o << std::setprecision(12);
  for (const auto& s : states) {
    const Quat q = quat_canonical(s.T_WI.quat());
    o << s.t_ns << ',' << s.T_WI.p.x() << ',' << s.T_WI.p.y() << ',' << s.T_WI.p.z() << ',' << q.w() << ',' << q.x()
      << ',' << q.y() << ',' << q.z() << ',' << s.v_IinW_mps.x() << ',' << s.v_IinW_mps.y() << ',' << s.v_IinW_mps.z()
      << ',' << s.bias_gyro_radps.x() << ',' << s.bias_gyro_radps.y() << ',' << s.bias_gyro_radps.z() << ','
      << s.bias_accel_mps2.x() << ',' << s.bias_accel_mps2.y() << ',' << s.bias_accel_mps2.z() << '\n';
  }
}

// ---------------------------------------------------------------------------------------------
// Streams imu0/data.csv with one sample of look-ahead.
struct DatasetReader::ImuStream {
  LineReader reader;
  EventFn warn;
  SensorCounts* counts;
  std::optional<ImuSample> head;
  TimeNs last_t = std::numeric_limits<TimeNs>::min();
  TimeNs gap_ns = 0;  // a step longer than this is reported (0: the rate is unknown)

  // rate_hz: the sensor.yaml's rate; a gap of more than 10 of its periods is reported (the rows
  // are kept: the filter integrates across the gap, which the user should know about).
  ImuStream(const std::string& path, EventFn w, SensorCounts* c, double rate_hz)
      : reader(path), warn(std::move(w)), counts(c), gap_ns(rate_hz > 0 ? sec_to_ns(10.0 / rate_hz) : 0) {
    advance();
  }
  void advance() {
    head.reset();
    std::string line;
    while (reader.next(&line)) {
      ++counts->rows;
      const auto f = split_fields(line, ",");
      if (f.size() != 7) {
        emit(warn, EventKind::DataSkipped,
             reader.where() + "expected 7 columns, found " + std::to_string(f.size()) + "; IMU row skipped");
        ++counts->skipped;
        continue;
      }
      long long t = 0;
      double v[6];
      bool ok = parse_int64(f[0], &t);
      for (int k = 0; ok && k < 6; ++k) ok = parse_double(f[k + 1], &v[k]);
      if (!ok) {
        emit(warn, EventKind::DataSkipped, reader.where() + "non-numeric, NaN or Inf value; IMU row skipped");
        ++counts->skipped;
        continue;
      }
      if (t <= last_t) {
        emit(warn, EventKind::DataSkipped,
             reader.where() + "timestamp " + f[0] + (t == last_t ? " repeats" : " goes backwards") +
                 "; IMU row skipped");
        ++counts->skipped;
        continue;
      }
      if (gap_ns > 0 && last_t != std::numeric_limits<TimeNs>::min() && t - last_t > gap_ns) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), "gap of %.3f s in the IMU data before this row (more than 10 periods)",
                      ns_to_sec(t - last_t));
        Event e = data_event(EventKind::DataGap, reader.where() + buf);
        e.t_ns = t;
        e.values[1] = ns_to_sec(t - last_t);
        if (warn) warn(e);
      }
      last_t = t;
      ImuSample s;
      s.t_ns = t;
      s.gyro_radps = Vec3(v[0], v[1], v[2]);
      s.accel_mps2 = Vec3(v[3], v[4], v[5]);
      head = s;
      return;
    }
  }
};

namespace {

// depth0/data.csv: `timestamp [ns], pressure [Pa], temperature [degC]`; a row that is not three
// finite numbers, holds a pressure <= 0, or does not advance in time is skipped and named.
std::vector<PressureSample> read_depth_csv(const std::string& path, const EventFn& warn, SensorCounts* counts) {
  LineReader reader(path);
  std::vector<PressureSample> out;
  std::string line;
  TimeNs last_t = std::numeric_limits<TimeNs>::min();
  while (reader.next(&line)) {
    ++counts->rows;
    const auto f = split_fields(line, ",");
    long long t = 0;
    double p = 0.0, temp = 0.0;
    std::string why;
    if (f.size() != 3)
      why = "expected 3 columns, found " + std::to_string(f.size());
    else if (!parse_int64(f[0], &t) || !parse_double(f[1], &p) || !parse_double(f[2], &temp))
      why = "non-numeric, NaN or Inf value";
    else if (!(p > 0.0))
      why = "pressure " + f[1] + " Pa is not an absolute pressure";
    else if (t <= last_t)
      why = "timestamp " + f[0] + (t == last_t ? " repeats" : " goes backwards");
    if (!why.empty()) {
      emit(warn, EventKind::DataSkipped, reader.where() + why + "; depth row skipped");
      ++counts->skipped;
      continue;
    }
    last_t = t;
    out.push_back({t, p, temp});
  }
  return out;
}

// dvl0/data.csv: `timestamp, vx, vy, vz, fom, altitude, valid, (v_i, distance_i, valid_i) x 4`. A
// row that is not 19 finite numbers, has a flag other than 0 or 1, a negative fom, altitude or
// distance, a speed no vehicle has, a valid ping with 1 or 2 valid beams, or that does not advance
// in time is skipped and named. A valid ping whose four beams are all 0 (invalid, no numbers) is a
// velocity-only ping (a source that gives v_D alone, as a ROS twist does): fom is its sigma.
std::vector<DvlSample> read_dvl_csv(const std::string& path, const EventFn& warn, SensorCounts* counts) {
  constexpr double kMaxSpeedMps = 20.0;
  LineReader reader(path);
  std::vector<DvlSample> out;
  std::string line;
  TimeNs last_t = std::numeric_limits<TimeNs>::min();
  while (reader.next(&line)) {
    ++counts->rows;
    const auto f = split_fields(line, ",");
    std::string why;
    DvlSample d;
    std::array<double, 18> x{};
    long long t = 0;
    if (f.size() != 19) {
      why = "expected 19 columns, found " + std::to_string(f.size());
    } else {
      bool ok = parse_int64(f[0], &t);
      for (std::size_t i = 0; i < x.size() && ok; ++i) ok = parse_double(f[i + 1], &x[i]);
      if (!ok) why = "non-numeric, NaN or Inf value";
    }
    auto flag = [](double v) { return v == 0.0 || v == 1.0; };
    if (why.empty()) {
      d.t_ns = t;
      d.v_D_mps = Vec3(x[0], x[1], x[2]);
      d.fom_mps = x[3];
      d.altitude_m = x[4];
      d.valid = x[5] == 1.0;
      d.has_beams = true;
      int valid_beams = 0;
      bool beam_numbers = false;
      bool flags = flag(x[5]), negative = x[3] < 0.0 || x[4]<0.0, fast = d.v_D_mps.norm()> kMaxSpeedMps;
      for (int i = 0; i < 4; ++i) {
        DvlBeam& b = d.beams[static_cast<std::size_t>(i)];
        b.velocity_mps = x[6 + 3 * i];
        b.distance_m = x[7 + 3 * i];
        flags = flags && flag(x[8 + 3 * i]);
        b.valid = x[8 + 3 * i] == 1.0;
        valid_beams += b.valid ? 1 : 0;
        beam_numbers = beam_numbers || b.velocity_mps != 0.0 || b.distance_m != 0.0;
        negative = negative || b.distance_m < 0.0;
        fast = fast || std::abs(b.velocity_mps) > kMaxSpeedMps;
      }
      if (!flags)
        why = "a validity flag is not 0 or 1";
      else if (negative)
        why = "a negative figure of merit, altitude or beam distance";
      else if (fast)
        why = "a velocity over " + std::to_string(static_cast<int>(kMaxSpeedMps)) + " m/s";
      else if (d.valid && valid_beams < 3 && (valid_beams > 0 || beam_numbers))
        why = "marked valid with " + std::to_string(valid_beams) + " valid beams (at least 3 make a velocity)";
      else if (t <= last_t)
        why = "timestamp " + f[0] + (t == last_t ? " repeats" : " goes backwards");
      d.has_beams = !(d.valid && valid_beams == 0);  // else a velocity-only ping
    }
    if (!why.empty()) {
      emit(warn, EventKind::DataSkipped, reader.where() + why + "; DVL row skipped");
      ++counts->skipped;
      continue;
    }
    last_t = t;
    out.push_back(d);
  }
  return out;
}

}  // namespace

DatasetReader::DatasetReader(const std::string& seq_dir, DatasetReaderOptions options, EventFn on_event)
    : dir_(seq_dir), opt_(std::move(options)), on_event_(std::move(on_event)) {
  if (on_event_) warn_ = [this](const std::string& msg) { emit(on_event_, EventKind::DataSkipped, msg); };
  const fs::path mav = fs::path(seq_dir) / "mav0";
  if (!fs::is_directory(mav)) throw InputError(seq_dir + ": not a sequence folder (no mav0/)");
  const fs::path imu_dir = mav / "imu0";
  if (!fs::exists(imu_dir / "sensor.yaml")) throw InputError((imu_dir / "sensor.yaml").string() + ": missing");
  rig_.imu0 = read_sensor_yaml((imu_dir / "sensor.yaml").string(), "imu0");
  if (!rig_.imu0.imu) throw InputError((imu_dir / "sensor.yaml").string() + ": not an IMU sensor.yaml");
  if (opt_.use_imu) {
    if (!fs::exists(imu_dir / "data.csv")) throw InputError((imu_dir / "data.csv").string() + ": missing");
    imu_ = std::make_unique<ImuStream>((imu_dir / "data.csv").string(), on_event_, &counts_["imu0"], rig_.imu0.rate_hz);
  }
  // A sensor folder without its sensor.yaml stops the run when the sensor is used; when it is
  // not (a camera folder in a sonar-only run, say), the folder is ignored and the run says so.
  auto load_sensor = [&](const std::string& name, bool used) -> std::optional<SensorInfo> {
    const fs::path d = mav / name;
    if (!fs::is_directory(d)) return std::nullopt;
    if (!fs::exists(d / "sensor.yaml")) {
      if (used) throw InputError((d / "sensor.yaml").string() + ": missing");
      emit(on_event_, EventKind::DataNote,
           (d / "sensor.yaml").string() + ": missing; " + name + " is not used, so the folder is ignored");
      return std::nullopt;
    }
    return read_sensor_yaml((d / "sensor.yaml").string(), name);
  };
  auto load_index = [&](const std::string& name) {
    int skipped = 0;
    const fs::path csv = mav / name / "data.csv";
    if (!fs::exists(csv)) throw InputError(csv.string() + ": missing");
    auto rows = read_file_index(csv.string(), warn_, &skipped);
    counts_[name].rows = static_cast<long long>(rows.size()) + skipped;
    counts_[name].skipped += skipped;
    return rows;
  };
  rig_.cam0 = load_sensor("cam0", opt_.use_cameras);
  rig_.cam1 = load_sensor("cam1", opt_.use_cameras);
  rig_.sonar0 = load_sensor("sonar0", opt_.use_sonar);
  if (rig_.cam0 && !rig_.cam0->camera) throw InputError("cam0/sensor.yaml: not a camera");
  if (rig_.cam1 && !rig_.cam1->camera) throw InputError("cam1/sensor.yaml: not a camera");
  if (rig_.cam0) cam0_rows_ = load_index("cam0");
  if (rig_.cam1) cam1_rows_ = load_index("cam1");
  // A stereo frame is a cam0 row and the cam1 row of the same timestamp; a cam1 row that no cam0
  // row pairs with is never read (real EuRoC folders end with such rows), and the run says so.
  if (rig_.cam0 && rig_.cam1) {
    std::vector<TimeNs> cam0_t;
    cam0_t.reserve(cam0_rows_.size());
    for (const FileRow& r : cam0_rows_) cam0_t.push_back(r.t_ns);
    std::sort(cam0_t.begin(), cam0_t.end());
    const std::string cam1_csv = (mav / "cam1" / "data.csv").string();
    for (const FileRow& r : cam1_rows_) {
      if (std::binary_search(cam0_t.begin(), cam0_t.end(), r.t_ns)) continue;
      ++counts_["cam1"].skipped;
      emit(on_event_, EventKind::DataSkipped,
           cam1_csv + ": timestamp " + std::to_string(r.t_ns) + " (" + r.file +
               ") has no cam0 row with the same timestamp; cam1 row not used");
    }
  }
  if (rig_.sonar0) {
    const fs::path d = mav / "sonar0";
    if (fs::exists(d / "data.csv")) {
      sonar_rows_ = load_index("sonar0");
    } else {
      // Native recordings (e.g. Sonar 3D-15 .sonar files) instead of an index of PCD files.
      std::vector<std::string> recs;
      for (const auto& e : fs::directory_iterator(d))
        if (e.path().extension() == ".sonar") recs.push_back(e.path().string());
      std::sort(recs.begin(), recs.end());
      if (recs.empty()) throw InputError((d / "data.csv").string() + ": missing (and no .sonar recording)");
      if (!opt_.sonar_recording_loader)
        throw InputError(d.string() + ": holds .sonar recordings but no reader for them was given");
      for (const auto& r : recs) {
        auto scans = opt_.sonar_recording_loader(r, warn_);
        for (auto& s : scans) {
          if (!sonar_recorded_.empty() && s.t_ns <= sonar_recorded_.back().t_ns) {
            emit(on_event_, EventKind::DataSkipped, s.source + ": scan time does not increase; scan skipped");
            ++counts_["sonar0"].skipped;
            continue;
          }
          sonar_recorded_.push_back(std::move(s));
        }
      }
      counts_["sonar0"].rows = static_cast<long long>(sonar_recorded_.size());
      for (const auto& s : sonar_recorded_) sonar_rows_.push_back({s.t_ns, s.source});
    }
  }
  rig_.depth0 = load_sensor("depth0", opt_.use_depth);
  if (rig_.depth0 && !rig_.depth0->pressure) throw InputError("depth0/sensor.yaml: not a pressure sensor");
  if (rig_.depth0 && opt_.use_depth) {
    const fs::path csv = mav / "depth0" / "data.csv";
    if (!fs::exists(csv)) throw InputError(csv.string() + ": missing");
    depth_ = read_depth_csv(csv.string(), on_event_, &counts_["depth0"]);
  }
  rig_.dvl0 = load_sensor("dvl0", opt_.use_dvl);
  if (rig_.dvl0 && !rig_.dvl0->dvl) throw InputError("dvl0/sensor.yaml: not a DVL (sensor_type: dvl)");
  if (rig_.dvl0 && opt_.use_dvl) {
    const fs::path csv = mav / "dvl0" / "data.csv";
    if (!fs::exists(csv)) throw InputError(csv.string() + ": missing");
    dvl_ = read_dvl_csv(csv.string(), on_event_, &counts_["dvl0"]);
  }
  const fs::path gt = mav / "state_groundtruth_estimate0" / "data.csv";
  if (fs::exists(gt)) {
    int skipped = 0;
    ground_truth_ = read_groundtruth_csv(gt.string(), warn_, &skipped);
    counts_["groundtruth"].rows = static_cast<long long>(ground_truth_.size()) + skipped;
    counts_["groundtruth"].skipped = skipped;
  }
}

DatasetReader::StereoPaths DatasetReader::stereo_paths(size_t cam0_row) const {
  const fs::path mav = fs::path(dir_) / "mav0";
  const FileRow& row = cam0_rows_[cam0_row];
  StereoPaths p;
  p.left = (mav / "cam0" / "data" / row.file).string();
  if (rig_.cam1) {
    auto it = std::lower_bound(cam1_rows_.begin(), cam1_rows_.end(), row.t_ns,
                               [](const FileRow& r, TimeNs t) { return r.t_ns < t; });
    if (it == cam1_rows_.end() || it->t_ns != row.t_ns)
      p.right_missing = true;
    else
      p.right = (mav / "cam1" / "data" / it->file).string();
  }
  return p;
}

namespace {

// The file's own pixels (IMREAD_UNCHANGED) in *image. Colour (8-bit, 3 or 4 channels) with
// grey: converted by bgr_to_grey, the front-end's own conversion, so that grey and colour reads
// give the same estimate (libpng's grey decoding rounds differently); with grey_copy: kept, and
// the converted copy in *grey. An unreadable file leaves *image empty (reported by the caller).
struct GreyMode {
  bool grey = false, grey_copy = false;
};
void decode_image(const std::string& path, GreyMode mode, cv::Mat* image, cv::Mat* grey) {
  *image = cv::Mat();
  *grey = cv::Mat();
  if (path.empty()) return;
  try {
    cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
    const bool colour = img.depth() == CV_8U && (img.channels() == 3 || img.channels() == 4);
    if (colour && mode.grey) {
      bgr_to_grey(img, image);
      return;
    }
    if (colour && mode.grey_copy) bgr_to_grey(img, grey);
    *image = std::move(img);
  } catch (const cv::Exception&) {
    *image = cv::Mat();
    *grey = cv::Mat();
  }
}

// image_format_problem for a decoded image of a camera with a sensor.yaml ("" for an empty image
// or a camera without intrinsics).
std::string image_problem(const cv::Mat& img, const std::optional<SensorInfo>& cam) {
  return img.empty() || !cam || !cam->camera ? std::string() : image_format_problem(img, *cam->camera);
}

// The two images of a stereo row, decoded.
struct DecodedPair {
  cv::Mat left, right, left_grey, right_grey;
};

}  // namespace

// Decodes the stereo pairs of cam0 rows first, first + 1, ... on `threads` worker threads, at
// most `ahead` rows past the one the consumer asked for last. Workers claim rows in order, so a
// row the consumer asks for is always claimed; finished pairs wait in a map keyed by row.
class DatasetReader::Decoder {
 public:
  Decoder(const DatasetReader& reader, size_t first, int ahead, int threads, GreyMode grey)
      : reader_(reader),
        ahead_(static_cast<size_t>(std::max(ahead, 1))),
        grey_(grey),
        next_row_(first),
        wanted_(first) {
    for (int k = 0; k < std::max(threads, 1); ++k) threads_.emplace_back([this] { loop(); });
  }
  ~Decoder() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;

  // The decoded pair of cam0 row i (rows before i that were skipped unread are dropped).
  void take(size_t i, StereoFrame* f) {
    std::unique_lock<std::mutex> lock(mutex_);
    wanted_ = std::max(wanted_, i);
    ready_.erase(ready_.begin(), ready_.lower_bound(i));
    changed_.notify_all();  // room for the workers, which may wait on a full window
    changed_.wait(lock, [&] { return ready_.count(i) > 0; });
    auto it = ready_.find(i);
    f->left = std::move(it->second.left);
    f->right = std::move(it->second.right);
    f->left_grey = std::move(it->second.left_grey);
    f->right_grey = std::move(it->second.right_grey);
    ready_.erase(it);
    wanted_ = i + 1;
    lock.unlock();
    changed_.notify_all();
  }

 private:
  void loop() {
    const size_t rows = reader_.cam0_rows_.size();
    for (;;) {
      size_t i;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [this, rows] { return stop_ || next_row_ >= rows || next_row_ < wanted_ + ahead_; });
        if (stop_ || next_row_ >= rows) return;
        i = next_row_++;
      }
      const StereoPaths p = reader_.stereo_paths(i);
      DecodedPair pair;
      std::error_code ec;
      if (!p.right_missing && fs::exists(p.left, ec) && (p.right.empty() || fs::exists(p.right, ec))) {
        decode_image(p.left, grey_, &pair.left, &pair.left_grey);
        decode_image(p.right, grey_, &pair.right, &pair.right_grey);
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (i >= wanted_) ready_.emplace(i, std::move(pair));  // else the consumer skipped it
      }
      changed_.notify_all();
    }
  }

  const DatasetReader& reader_;
  const size_t ahead_;
  const GreyMode grey_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<size_t, DecodedPair> ready_;
  size_t next_row_;  // the next row a worker claims
  size_t wanted_;    // the row the consumer takes next (at least)
  bool stop_ = false;
  std::vector<std::thread> threads_;  // last: they start once the members above exist
};

DatasetReader::~DatasetReader() = default;

bool DatasetReader::next_stereo(StereoFrame* f) {
  // Consumes exactly one row, so that the merge in next() re-checks the order after a skip.
  if (cam_i_ < cam0_rows_.size()) {
    const size_t i = cam_i_++;
    const StereoPaths p = stereo_paths(i);
    SensorCounts& c = counts_["cam0"];
    f->t_ns = cam0_rows_[i].t_ns;
    f->left_path = p.left;
    f->right_path = p.right;
    f->t_right_ns = f->t_ns;
    if (p.right_missing) {
      emit(on_event_, EventKind::DataSkipped, f->left_path + ": no cam1 image with the same timestamp; frame skipped");
      ++c.skipped;
      return false;
    }
    if (!fs::exists(f->left_path) || (!f->right_path.empty() && !fs::exists(f->right_path))) {
      emit(on_event_, EventKind::DataSkipped,
           (fs::exists(f->left_path) ? f->right_path : f->left_path) + ": image file missing; frame skipped");
      ++c.skipped;
      return false;
    }
    if (opt_.load_images) {
      const GreyMode mode{opt_.grey_images, opt_.grey_copies};
      if (opt_.decode_ahead_frames > 0) {
        if (!decoder_)
          decoder_ = std::make_unique<Decoder>(*this, i, opt_.decode_ahead_frames, opt_.decode_threads, mode);
        decoder_->take(i, f);
      } else {
        decode_image(f->left_path, mode, &f->left, &f->left_grey);
        decode_image(f->right_path, mode, &f->right, &f->right_grey);
      }
      if (f->left.empty() || (!f->right_path.empty() && f->right.empty())) {
        emit(on_event_, EventKind::DataSkipped,
             (f->left.empty() ? f->left_path : f->right_path) + ": image unreadable; frame skipped");
        ++c.skipped;
        return false;
      }
      // One image of another size or format than its camera's is skipped like an unreadable one
      // (the front-end would refuse it and stop the run).
      const std::string bad_left = image_problem(f->left, rig_.cam0), bad_right = image_problem(f->right, rig_.cam1);
      if (!bad_left.empty() || (!f->right_path.empty() && !bad_right.empty())) {
        emit(
            on_event_, EventKind::DataSkipped,
            (bad_left.empty() ? f->right_path + ": " + bad_right : f->left_path + ": " + bad_left) + "; frame skipped");
        ++c.skipped;
        return false;
      }
    }
    ++c.emitted;
    return true;
  }
  return false;
}

bool DatasetReader::next_sonar(SonarScan* s) {
  const fs::path dir = fs::path(dir_) / "mav0" / "sonar0" / "data";
  SensorCounts& c = counts_["sonar0"];
  if (sonar_i_ < sonar_rows_.size()) {
    const size_t i = sonar_i_++;
    if (!sonar_recorded_.empty()) {
      *s = std::move(sonar_recorded_[i]);
      ++c.emitted;
      return true;
    }
    const std::string path = (dir / sonar_rows_[i].file).string();
    try {
      int dropped = 0;
      read_pcd(path, s, &dropped);
      if (dropped > 0)
        emit(on_event_, EventKind::DataNote, path + ": " + std::to_string(dropped) + " non-finite points dropped");
    } catch (const InputError& e) {
      emit(on_event_, EventKind::DataSkipped, std::string(e.what()) + "; scan skipped");
      ++c.skipped;
      return false;
    }
    s->t_ns = sonar_rows_[i].t_ns;
    s->source = path;
    ++c.emitted;
    return true;
  }
  return false;
}

bool DatasetReader::next(Measurement* m) {
  constexpr TimeNs kEnd = std::numeric_limits<TimeNs>::max();
  for (;;) {  // one pass per consumed row; a skipped row re-checks the merge order
    const TimeNs t_imu = (imu_ && imu_->head) ? imu_->head->t_ns : kEnd;
    const TimeNs t_cam = (opt_.use_cameras && cam_i_ < cam0_rows_.size()) ? cam0_rows_[cam_i_].t_ns : kEnd;
    const TimeNs t_son = (opt_.use_sonar && sonar_i_ < sonar_rows_.size()) ? sonar_rows_[sonar_i_].t_ns : kEnd;
    const TimeNs t_dep = depth_i_ < depth_.size() ? depth_[depth_i_].t_ns : kEnd;
    const TimeNs t_dvl = dvl_i_ < dvl_.size() ? dvl_[dvl_i_].t_ns : kEnd;
    if (t_imu == kEnd && t_cam == kEnd && t_son == kEnd && t_dep == kEnd && t_dvl == kEnd) return false;
    if (t_dvl < t_imu && t_dvl < t_cam && t_dvl < t_son && t_dvl < t_dep) {
      *m = dvl_[dvl_i_++];
      ++counts_["dvl0"].emitted;
      return true;
    }
    if (t_dep < t_imu && t_dep < t_cam && t_dep < t_son) {
      *m = depth_[depth_i_++];
      ++counts_["depth0"].emitted;
      return true;
    }
    if (t_imu <= t_cam && t_imu <= t_son) {
      *m = *imu_->head;
      ++counts_["imu0"].emitted;
      imu_->advance();
      return true;
    }
    if (t_cam <= t_son) {
      StereoFrame f;
      if (next_stereo(&f)) {
        *m = std::move(f);
        return true;
      }
      continue;
    }
    SonarScan s;
    if (next_sonar(&s)) {
      *m = std::move(s);
      return true;
    }
  }
}

// ---------------------------------------------------------------------------------------------
struct DatasetWriter::Files {
  std::ofstream imu, cam0, cam1, sonar, depth, dvl;
  std::vector<GroundTruthState> gt;
  bool closed = false;
};

namespace {

// Opens the CSV index p (making its folder, and with_data the folder's data/ beside it).
void open_csv(std::ofstream& o, const fs::path& p, const char* header, bool with_data) {
  fs::create_directories(with_data ? p.parent_path() / "data" : p.parent_path());
  o.open(p);
  if (!o) throw InputError(p.string() + ": cannot write file");
  o << header << '\n';
  o << std::setprecision(17);
}

}  // namespace

// The IMU and ground-truth files always exist; a camera or sonar folder is made with its first
// data (or its sensor.yaml), so a sequence without a sensor has no empty folder for it.
DatasetWriter::DatasetWriter(const std::string& seq_dir) : dir_(seq_dir), f_(std::make_unique<Files>()) {
  const fs::path mav = fs::path(seq_dir) / "mav0";
  fs::create_directories(mav / "state_groundtruth_estimate0");
  open_csv(f_->imu, mav / "imu0" / "data.csv",
           "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
           "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]",
           false);
}

DatasetWriter::~DatasetWriter() {
  try {
    close();
  } catch (...) {
  }
}

void DatasetWriter::write_sensor(const SensorInfo& info) {
  const fs::path d = fs::path(dir_) / "mav0" / info.name;
  fs::create_directories(d);
  write_sensor_yaml((d / "sensor.yaml").string(), info);
}

void DatasetWriter::add_imu(const ImuSample& s) {
  f_->imu << s.t_ns << ',' << s.gyro_radps.x() << ',' << s.gyro_radps.y() << ',' << s.gyro_radps.z() << ','
          << s.accel_mps2.x() << ',' << s.accel_mps2.y() << ',' << s.accel_mps2.z() << '\n';
}

void DatasetWriter::add_stereo(TimeNs t_ns, const cv::Mat& left, const cv::Mat& right) {
  const fs::path mav = fs::path(dir_) / "mav0";
  const std::string name = std::to_string(t_ns) + ".png";
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
  if (!f_->cam0.is_open()) {
    open_csv(f_->cam0, mav / "cam0" / "data.csv", "#timestamp [ns],filename", true);
    open_csv(f_->cam1, mav / "cam1" / "data.csv", "#timestamp [ns],filename", true);
  }
  if (!cv::imwrite((mav / "cam0" / "data" / name).string(), left, params) ||
      !cv::imwrite((mav / "cam1" / "data" / name).string(), right, params))
    throw InputError((mav / "cam0" / "data" / name).string() + ": cannot write image");
  f_->cam0 << t_ns << ',' << name << '\n';
  f_->cam1 << t_ns << ',' << name << '\n';
}

void DatasetWriter::add_sonar(const SonarScan& scan) {
  const std::string name = std::to_string(scan.t_ns) + ".pcd";
  if (!f_->sonar.is_open())
    open_csv(f_->sonar, fs::path(dir_) / "mav0" / "sonar0" / "data.csv", "#timestamp [ns],filename", true);
  write_pcd((fs::path(dir_) / "mav0" / "sonar0" / "data" / name).string(), scan);
  f_->sonar << scan.t_ns << ',' << name << '\n';
}

const char* dvl_csv_header() {
  return "#timestamp [ns],vx [m s^-1],vy [m s^-1],vz [m s^-1],fom [m s^-1],altitude [m],valid,"
         "v_0 [m s^-1],distance_0 [m],valid_0,v_1 [m s^-1],distance_1 [m],valid_1,"
         "v_2 [m s^-1],distance_2 [m],valid_2,v_3 [m s^-1],distance_3 [m],valid_3";
}

void write_dvl_row(std::ostream& o, const DvlSample& s) {
  const std::streamsize precision = o.precision(9);
  o << s.t_ns << ',' << s.v_D_mps.x() << ',' << s.v_D_mps.y() << ',' << s.v_D_mps.z() << ',' << s.fom_mps << ','
    << s.altitude_m << ',' << (s.valid ? 1 : 0);
  for (const DvlBeam& b : s.beams) o << ',' << b.velocity_mps << ',' << b.distance_m << ',' << (b.valid ? 1 : 0);
  o << '\n';
  o.precision(precision);
}

void DatasetWriter::add_dvl(const DvlSample& s) {
  if (!f_->dvl.is_open()) open_csv(f_->dvl, fs::path(dir_) / "mav0" / "dvl0" / "data.csv", dvl_csv_header(), false);
  write_dvl_row(f_->dvl, s);
}

void DatasetWriter::add_pressure(const PressureSample& s) {
  if (!f_->depth.is_open()) {
    open_csv(f_->depth, fs::path(dir_) / "mav0" / "depth0" / "data.csv",
             "#timestamp [ns],pressure [Pa],temperature [degC]", false);
    f_->depth << std::setprecision(10);
  }
  f_->depth << s.t_ns << ',' << s.pressure_pa << ',' << s.temperature_degc << '\n';
}

void DatasetWriter::add_groundtruth(const GroundTruthState& s) { f_->gt.push_back(s); }

void DatasetWriter::close() {
  if (f_->closed) return;
  f_->closed = true;
  f_->imu.close();
  f_->cam0.close();
  f_->cam1.close();
  f_->sonar.close();
  f_->depth.close();
  f_->dvl.close();
  write_groundtruth_csv((fs::path(dir_) / "mav0" / "state_groundtruth_estimate0" / "data.csv").string(), f_->gt);
}

}  // namespace viso
