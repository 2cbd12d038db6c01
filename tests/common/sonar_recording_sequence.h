#pragma once
// A sonar + IMU sequence folder around a native sonar recording (e.g. the real
// shared/data/ship_short.sonar): no cameras, a still IMU at 200 Hz from 0.1 s before the first
// ping time to 0.1 s after the last (the recording's wall-clock times), and the recording copied
// into sonar0/ in place of PCD files.
#include <filesystem>
#include <string>

#include "viso/core/dataset.h"

namespace viso_test {

inline void write_sonar_recording_sequence(const std::filesystem::path& dir, const std::string& recording,
                                           viso::TimeNs first_ping_ns, viso::TimeNs last_ping_ns) {
  namespace fs = std::filesystem;
  {
    viso::DatasetWriter w(dir.string());
    viso::SensorInfo imu;
    imu.name = "imu0";
    imu.sensor_type = "imu";
    imu.rate_hz = 200;
    imu.imu = viso::ImuNoise{};
    w.write_sensor(imu);
    viso::SensorInfo son;
    son.name = "sonar0";
    son.sensor_type = "sonar3d";
    son.rate_hz = 5;
    son.sonar = viso::SonarGeometry{};
    w.write_sensor(son);
    for (viso::TimeNs t = first_ping_ns - 100000000; t < last_ping_ns + 100000000; t += 5000000) {
      viso::ImuSample s;
      s.t_ns = t;
      s.accel_mps2 = viso::Vec3(0, 0, 9.81);
      w.add_imu(s);
    }
    w.close();
  }
  fs::remove_all(dir / "mav0" / "cam0");
  fs::remove_all(dir / "mav0" / "cam1");
  fs::remove_all(dir / "mav0" / "sonar0" / "data");
  fs::remove(dir / "mav0" / "sonar0" / "data.csv");
  fs::copy_file(recording, dir / "mav0" / "sonar0" / fs::path(recording).filename());
}

}  // namespace viso_test
