// The recorder of `viso live --record`: what it is handed comes back unchanged through the
// sequence reader (IMU doubles, image pixels, scan points), pressure and DVL pings as depth0 and
// dvl0 rows, and a full
// queue drops frames (counted) but never IMU rows.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "../common/process_temp_dir.h"
#include "viso/core/errors.h"
#include "viso/io/dataset.h"
#include "viso/live/recorder.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"

namespace fs = std::filesystem;
using viso::live::Recorder;

namespace {

fs::path simulated(const std::string& name) {
  const fs::path dir = viso_test::process_temp_dir() / name;
  fs::remove_all(dir);
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 1.5;
  c.seed = 3;
  viso::sim::simulate_sequence(c, (dir / "seq").string());
  return dir;
}

std::vector<viso::Measurement> read_all(const fs::path& seq) {
  viso::DatasetReader reader(seq.string());
  std::vector<viso::Measurement> out;
  viso::Measurement m;
  while (reader.next(&m)) out.push_back(m);
  return out;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

}  // namespace

TEST_CASE("recorder: a sequence handed to it reads back unchanged, with the rig, the pressure and DVL rows",
          "[live][integration]") {
  const fs::path dir = simulated("recorder_roundtrip");
  const std::vector<viso::Measurement> in = read_all(dir / "seq");
  viso::DatasetReader reader((dir / "seq").string());
  const fs::path rec = dir / "rec";
  {
    Recorder r(rec.string(), reader.rig(), (dir / "seq").string(), true, true, true, true);
    for (const auto& m : in) {
      if (const auto* s = std::get_if<viso::ImuSample>(&m)) r.imu(*s);
      if (const auto* f = std::get_if<viso::StereoFrame>(&m)) r.frame(*f);
      if (const auto* c = std::get_if<viso::SonarScan>(&m)) r.scan(*c);
    }
    r.pressure({1'000'000'000, 101325.0 + 9.81 * 997.0 * 2.0, 14.5});
    r.pressure({1'100'000'000, 101325.0 + 9.81 * 997.0 * 2.1, 14.5});
    viso::DvlSample ping;
    ping.t_ns = 1'050'000'000;
    ping.v_D_mps = viso::Vec3(0.2, -0.05, 0.01);
    ping.fom_mps = 0.002, ping.altitude_m = 1.25, ping.valid = true, ping.has_beams = true;
    for (int i = 0; i < 4; ++i) ping.beams[static_cast<size_t>(i)] = {0.01 * (i + 1), 1.3 + 0.01 * i, i != 1};
    r.dvl(ping);
    r.finish();
    const auto k = r.counts();
    CHECK(k.frames_dropped == 0);
    CHECK(k.scans_dropped == 0);
    CHECK(k.write_errors == 0);
    CHECK(k.pressure == 2);
    CHECK(k.dvl == 1);
    CHECK(r.error().empty());
  }
  const std::vector<viso::Measurement> out = read_all(rec);
  REQUIRE(out.size() == in.size());
  int imu = 0, frames = 0, scans = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    REQUIRE(in[i].index() == out[i].index());
    if (const auto* a = std::get_if<viso::ImuSample>(&in[i])) {
      const auto& b = std::get<viso::ImuSample>(out[i]);
      CHECK(a->t_ns == b.t_ns);
      CHECK(a->gyro_radps == b.gyro_radps);  // 17 digits: the same doubles
      CHECK(a->accel_mps2 == b.accel_mps2);
      ++imu;
    } else if (const auto* f = std::get_if<viso::StereoFrame>(&in[i])) {
      const auto& g = std::get<viso::StereoFrame>(out[i]);
      CHECK(f->t_ns == g.t_ns);
      CHECK(same_pixels(f->left, g.left));
      CHECK(same_pixels(f->right, g.right));
      ++frames;
    } else {
      const auto& a = std::get<viso::SonarScan>(in[i]);
      const auto& b = std::get<viso::SonarScan>(out[i]);
      CHECK(a.t_ns == b.t_ns);
      CHECK(a.points_So_m == b.points_So_m);
      CHECK(a.intensity == b.intensity);
      ++scans;
    }
  }
  CHECK(imu > 100);
  CHECK(frames > 10);
  CHECK(scans > 3);
  // The rig: the sequence's own sensor.yaml files, unchanged.
  auto text = [](const fs::path& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (const char* s : {"imu0", "cam0", "cam1", "sonar0"})
    CHECK(text(rec / "mav0" / s / "sensor.yaml") == text(dir / "seq" / "mav0" / s / "sensor.yaml"));
  std::ifstream depth(rec / "mav0" / "depth0" / "data.csv");
  std::string header, row;
  std::getline(depth, header);
  std::getline(depth, row);
  CHECK(header == "#timestamp [ns],pressure [Pa],temperature [degC]");
  CHECK(row.rfind("1000000000,120886.", 0) == 0);
  std::ifstream dvl(rec / "mav0" / "dvl0" / "data.csv");
  std::getline(dvl, header);
  std::getline(dvl, row);
  CHECK(header.rfind("#timestamp [ns],vx [m s^-1],", 0) == 0);
  CHECK(row == "1050000000,0.2,-0.05,0.01,0.002,1.25,1,0.01,1.3,1,0.02,1.31,0,0.03,1.32,1,0.04,1.33,1");
  // A second recording into the same folder is refused rather than mixed into it.
  CHECK_THROWS_WITH(Recorder(rec.string(), reader.rig(), "", true, true, true, true), Catch::Contains("already holds"));
}

TEST_CASE("recorder: a full queue drops frames and counts them, IMU rows are never dropped", "[live]") {
  const fs::path dir = viso_test::process_temp_dir() / "recorder_full";
  fs::remove_all(dir);
  viso::RigCalibration rig;
  rig.imu0.name = "imu0", rig.imu0.sensor_type = "imu", rig.imu0.imu = viso::ImuNoise{};
  viso::SensorInfo cam;
  cam.name = "cam0", cam.sensor_type = "camera", cam.camera = viso::CameraIntrinsics{};
  rig.cam0 = cam;
  // Room for one 640x480 grey image: frames pushed faster than PNG encoding can keep up overflow.
  Recorder r(dir.string(), rig, "", true, false, false, false, 640 * 480 + 100);
  viso::StereoFrame f;
  f.left = cv::Mat(480, 640, CV_8UC1);
  cv::randu(f.left, 0, 255);
  for (int i = 0; i < 50; ++i) {
    f.t_ns = 1'000'000'000LL + i * 50'000'000LL;
    r.frame(f);
    for (int k = 0; k < 10; ++k) r.imu({f.t_ns + k * 5'000'000LL, viso::Vec3(0, 0, 0.01), viso::Vec3(0, 0, 9.81)});
  }
  r.finish();
  const auto c = r.counts();
  CHECK(c.imu == 500);
  CHECK(c.frames + c.frames_dropped == 50);
  CHECK(c.frames >= 1);
  CHECK(c.frames_dropped > 0);
  std::ifstream csv(dir / "mav0" / "cam0" / "data.csv");
  int rows = -1;
  for (std::string line; std::getline(csv, line);) ++rows;
  CHECK(rows == static_cast<int>(c.frames));
}
