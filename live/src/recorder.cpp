#include "viso/live/recorder.h"

#include <filesystem>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>

#include "viso/core/errors.h"
#include "viso/io/dataset.h"
#include "viso/io/pcd.h"
#include "viso/io/sensor_yaml.h"

namespace viso::live {
namespace fs = std::filesystem;

namespace {

void open_csv(std::ofstream& f, const fs::path& dir, const char* header, bool with_data) {
  fs::create_directories(dir);
  if (with_data) fs::create_directories(dir / "data");
  f.open(dir / "data.csv");
  if (!f) throw InputError((dir / "data.csv").string() + ": cannot write file");
  f << header << '\n' << std::setprecision(17);
}

// The rig's file where it has one (so the recording's calibration is the very same text), else
// the calibration written from what was read.
void sensor_yaml(const fs::path& mav, const std::string& rig_dir, const SensorInfo& info) {
  const fs::path dst = mav / info.name / "sensor.yaml";
  if (!rig_dir.empty())
    for (const fs::path& src :
         {fs::path(rig_dir) / "mav0" / info.name / "sensor.yaml", fs::path(rig_dir) / info.name / "sensor.yaml"}) {
      std::error_code ec;
      if (fs::exists(src, ec) && fs::copy_file(src, dst, fs::copy_options::overwrite_existing, ec)) return;
    }
  write_sensor_yaml(dst.string(), info);
}

std::size_t image_bytes(const cv::Mat& m) { return m.empty() ? 0 : m.total() * m.elemSize(); }

}  // namespace

Recorder::Recorder(const std::string& dir, const RigCalibration& rig, const std::string& rig_dir, bool cameras,
                   bool sonar, bool pressure, bool dvl, std::size_t max_queued_bytes)
    : mav_((fs::path(dir) / "mav0").string()),
      cameras_(cameras && rig.cam0),
      sonar_(sonar && rig.sonar0),
      pressure_(pressure),
      dvl_(dvl),
      max_bytes_(max_queued_bytes) {
  const fs::path mav(mav_);
  if (fs::exists(mav / "imu0" / "data.csv"))
    throw InputError(dir + ": already holds a recording (mav0/imu0/data.csv); give another --record folder");
  std::error_code ec;
  fs::create_directories(mav, ec);
  if (ec) throw InputError(dir + ": cannot create the recording folder (" + ec.message() + ")");
  open_csv(imu_csv_, mav / "imu0",
           "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
           "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]",
           false);
  sensor_yaml(mav, rig_dir, rig.imu0);
  if (cameras_) {
    open_csv(cam_csv_[0], mav / "cam0", "#timestamp [ns],filename", true);
    sensor_yaml(mav, rig_dir, *rig.cam0);
    if (rig.cam1) {
      open_csv(cam_csv_[1], mav / "cam1", "#timestamp [ns],filename", true);
      sensor_yaml(mav, rig_dir, *rig.cam1);
    }
  }
  if (sonar_) {
    open_csv(sonar_csv_, mav / "sonar0", "#timestamp [ns],filename", true);
    sensor_yaml(mav, rig_dir, *rig.sonar0);
  }
  if (pressure_) {
    open_csv(depth_csv_, mav / "depth0", "#timestamp [ns],pressure [Pa],temperature [degC]", false);
    // Without the rig's depth0/sensor.yaml none is written: its fluid density and surface pressure
    // have no safe default, and the reader ignores the folder, saying so, until one is added.
    if (rig.depth0) sensor_yaml(mav, rig_dir, *rig.depth0);
  }
  if (dvl_) {
    open_csv(dvl_csv_, mav / "dvl0", dvl_csv_header(), false);
    if (rig.dvl0) sensor_yaml(mav, rig_dir, *rig.dvl0);  // likewise: beam_sigma_m_s has no default
  }
  writer_ = std::thread([this] { writer_loop(); });
}

Recorder::~Recorder() { finish(); }

void Recorder::push(Work w, std::size_t bytes) {
  {
    std::lock_guard<std::mutex> l(mutex_);
    if (stop_) return;
    // Only frames and scans carry bytes, and only they may be refused.
    if (bytes > 0 && queued_bytes_ + bytes > max_bytes_) {
      ++(std::holds_alternative<StereoFrame>(w) ? counts_.frames_dropped : counts_.scans_dropped);
      return;
    }
    queued_bytes_ += bytes;
    queue_.emplace_back(std::move(w), bytes);
  }
  cv_.notify_one();
}

void Recorder::imu(const ImuSample& s) { push(s, 0); }
void Recorder::pressure(const PressureSample& s) {
  if (pressure_) push(s, 0);
}
void Recorder::dvl(const DvlSample& s) {
  if (dvl_) push(s, 0);
}
void Recorder::frame(const StereoFrame& f) {
  if (!cameras_) return;
  // The images share their pixels with the estimator's copy (cv::Mat counts references); the
  // grey copies and paths are not recorded.
  StereoFrame r;
  r.t_ns = f.t_ns;
  r.t_right_ns = f.t_right_ns;
  r.left = f.left;
  r.right = f.right;
  const std::size_t bytes = image_bytes(f.left) + image_bytes(f.right) + 1;
  push(std::move(r), bytes);
}
void Recorder::scan(const SonarScan& s) {
  if (!sonar_) return;
  push(s, s.points_So_m.size() * 16 + 1);
}

void Recorder::writer_loop() {
  for (;;) {
    std::pair<Work, std::size_t> item;
    {
      std::unique_lock<std::mutex> l(mutex_);
      cv_.wait(l, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopped, and everything written
      item = std::move(queue_.front());
      queue_.pop_front();
    }
    write(item.first);
    std::lock_guard<std::mutex> l(mutex_);
    queued_bytes_ -= item.second;
  }
}

void Recorder::write(const Work& w) {
  const fs::path mav(mav_);
  std::string failed;
  if (const auto* s = std::get_if<ImuSample>(&w)) {
    imu_csv_ << s->t_ns << ',' << s->gyro_radps.x() << ',' << s->gyro_radps.y() << ',' << s->gyro_radps.z() << ','
             << s->accel_mps2.x() << ',' << s->accel_mps2.y() << ',' << s->accel_mps2.z() << '\n';
    if (!imu_csv_) failed = (mav / "imu0" / "data.csv").string();
  } else if (const auto* p = std::get_if<PressureSample>(&w)) {
    depth_csv_ << p->t_ns << ',' << p->pressure_pa << ',' << p->temperature_degc << '\n';
    if (!depth_csv_) failed = (mav / "depth0" / "data.csv").string();
  } else if (const auto* d = std::get_if<DvlSample>(&w)) {
    write_dvl_row(dvl_csv_, *d);
    if (!dvl_csv_) failed = (mav / "dvl0" / "data.csv").string();
  } else if (const auto* f = std::get_if<StereoFrame>(&w)) {
    const std::string name = std::to_string(f->t_ns) + ".png";
    const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 1};
    for (int c = 0; c < 2 && failed.empty(); ++c) {
      const cv::Mat& im = c ? f->right : f->left;
      if (im.empty() || !cam_csv_[c].is_open()) continue;
      const fs::path path = mav / (c ? "cam1" : "cam0") / "data" / name;
      bool ok = false;
      try {
        ok = cv::imwrite(path.string(), im, png);
      } catch (const cv::Exception&) {
      }
      if (!ok) failed = path.string();
      cam_csv_[c] << f->t_ns << ',' << name << '\n';
    }
  } else if (const auto* s = std::get_if<SonarScan>(&w)) {
    const std::string name = std::to_string(s->t_ns) + ".pcd";
    try {
      write_pcd((mav / "sonar0" / "data" / name).string(), *s);
      sonar_csv_ << s->t_ns << ',' << name << '\n';
    } catch (const InputError&) {
      failed = (mav / "sonar0" / "data" / name).string();
    }
  }
  std::lock_guard<std::mutex> l(mutex_);
  if (!failed.empty()) {
    ++counts_.write_errors;
    if (error_.empty()) error_ = failed + ": write failed (disk full?)";
    return;
  }
  if (std::holds_alternative<ImuSample>(w)) ++counts_.imu;
  if (std::holds_alternative<PressureSample>(w)) ++counts_.pressure;
  if (std::holds_alternative<DvlSample>(w)) ++counts_.dvl;
  if (std::holds_alternative<StereoFrame>(w)) ++counts_.frames;
  if (std::holds_alternative<SonarScan>(w)) ++counts_.scans;
}

void Recorder::finish() {
  {
    std::lock_guard<std::mutex> l(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
  if (writer_.joinable()) writer_.join();
  for (std::ofstream* f : {&imu_csv_, &depth_csv_, &dvl_csv_, &cam_csv_[0], &cam_csv_[1], &sonar_csv_})
    if (f->is_open()) f->close();
}

RecorderCounts Recorder::counts() const {
  std::lock_guard<std::mutex> l(mutex_);
  return counts_;
}

std::string Recorder::error() const {
  std::lock_guard<std::mutex> l(mutex_);
  return error_;
}

}  // namespace viso::live
