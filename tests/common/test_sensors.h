#pragma once
// The sensor.yaml contents the tests' sequence folders use: a 200 Hz IMU with the default noise
// densities and a 5 Hz sonar with the default Sonar 3D-15 geometry.
#include "viso/core/calibration.h"

namespace viso_test {

inline viso::SensorInfo imu_sensor_info() {
  viso::SensorInfo imu;
  imu.name = "imu0";
  imu.sensor_type = "imu";
  imu.rate_hz = 200;
  imu.imu = viso::ImuNoise{};
  return imu;
}

inline viso::SensorInfo sonar_sensor_info() {
  viso::SensorInfo so;
  so.name = "sonar0";
  so.sensor_type = "sonar3d";
  so.rate_hz = 5;
  so.sonar = viso::SonarGeometry{};
  return so;
}

}  // namespace viso_test
