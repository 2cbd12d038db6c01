#pragma once
// A sequence folder with a 100 Hz IMU over 0.1 s (stamps 1.00 .. 1.10 s) and one navigation
// sensor's folder (depth0, dvl0) as the test writes it, for the readers' tests.
#include <filesystem>
#include <fstream>
#include <string>

#include "process_temp_dir.h"

namespace viso_test {

inline void write_text(const std::filesystem::path& p, const std::string& s) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << s;
}

// sensor_yaml and csv are written to mav0/<sensor>/ when not empty.
inline std::filesystem::path write_nav_sequence(const std::string& name, const std::string& sensor,
                                                const std::string& sensor_yaml, const std::string& csv) {
  const std::filesystem::path seq = process_temp_dir() / name;
  std::filesystem::remove_all(seq);
  write_text(seq / "mav0/imu0/sensor.yaml",
             "sensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"
             "rate_hz: 100\ngyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\n"
             "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n");
  std::string imu = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  for (int k = 0; k <= 10; ++k) imu += std::to_string(1000000000LL + 10000000LL * k) + ",0,0,0,0,0,9.81\n";
  write_text(seq / "mav0/imu0/data.csv", imu);
  if (!sensor_yaml.empty()) write_text(seq / "mav0" / sensor / "sensor.yaml", sensor_yaml);
  if (!csv.empty()) write_text(seq / "mav0" / sensor / "data.csv", csv);
  return seq;
}

}  // namespace viso_test
