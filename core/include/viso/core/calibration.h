#pragma once
// Calibration structs: what a sensor.yaml (EuRoC structure, docs/data_formats.md) holds, per sensor.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "viso/core/geometry.h"
#include "viso/core/time.h"

namespace viso {

// The lens distortion models of Kalibr's pinhole camera (EuRoC sensor.yaml `distortion_model`):
// radial-tangential (OpenCV's plumb-bob: radius r of the normalised point, r' = r (1 + k1 r^2 +
// k2 r^4 + k3 r^6) plus the tangential p1, p2 terms) and equidistant (Kannala-Brandt, OpenCV's
// cv::fisheye: the angle theta = atan(r) off the axis, theta_d = theta (1 + k1 theta^2 +
// k2 theta^4 + k3 theta^6 + k4 theta^8), the point moved to radius theta_d).
enum class DistortionModel { kRadTan, kEquidistant };

// "" when `count` coefficients fit the model (radial-tangential: k1 k2 p1 p2, or five with OpenCV's
// k3; equidistant: k1 k2 k3 k4), else what was expected.
std::string distortion_count_problem(DistortionModel model, std::size_t count);

// Pinhole camera with radial-tangential or equidistant distortion, as in EuRoC / Kalibr.
struct CameraIntrinsics {
  int width = 752;
  int height = 480;
  double fu = 458.654, fv = 457.296, cu = 367.215, cv = 248.375;  // px
  DistortionModel model = DistortionModel::kRadTan;
  // radial-tangential: k1, k2, p1, p2, k3 (OpenCV's order); equidistant: k1, k2, k3, k4 (the fifth unused).
  std::array<double, 5> dist = {0.0, 0.0, 0.0, 0.0, 0.0};

  // Normalised undistorted coordinates -> distorted pixel. Optionally d(px)/d(normalised).
  Eigen::Vector2d distort_project(const Eigen::Vector2d& xy_n, Eigen::Matrix2d* d_px_d_xyn = nullptr) const;
  // Camera-frame point -> distorted pixel; false when behind the camera (z <= 1e-6).
  bool project(const Eigen::Vector3d& p_C, Eigen::Vector2d* px) const;
  // Distorted pixel -> normalised undistorted coordinates (iterative inversion). Equidistant:
  // a pixel whose ray is 90 deg or more off the axis has no normalised coordinates (NaN).
  Eigen::Vector2d undistort(const Eigen::Vector2d& px) const;
  bool in_image(const Eigen::Vector2d& px, double border = 0.0) const {
    return px.x() >= border && px.y() >= border && px.x() <= width - 1 - border && px.y() <= height - 1 - border;
  }
};

// IMU continuous-time noise densities (EuRoC sensor.yaml names and units).
struct ImuNoise {
  double gyroscope_noise_density = 1.6968e-04;     // rad / s / sqrt(Hz)
  double gyroscope_random_walk = 1.9393e-05;       // rad / s^2 / sqrt(Hz)
  double accelerometer_noise_density = 2.0000e-3;  // m / s^2 / sqrt(Hz)
  double accelerometer_random_walk = 3.0000e-3;    // m / s^3 / sqrt(Hz)
};

// 3D imaging sonar geometry (Water Linked Sonar 3D-15 class).
struct SonarGeometry {
  double fov_horizontal_deg = 90.0;
  double fov_vertical_deg = 40.0;
  int width = 256;  // beams across
  int height = 64;  // beams up-down
  double range_min_m = 0.3;
  double range_max_m = 15.0;
};

// A pressure (depth) sensor's sensor.yaml keys. Depth below the surface, positive down:
// (pressure - surface_pressure_pa) / (fluid_density_kg_m3 * gravity_m_s2).
struct PressureSensorParams {
  double noise_pa = 20.0;                 // white-noise sigma
  double fluid_density_kg_m3 = 997.0;     // 997 fresh water, 1025 sea water
  double surface_pressure_pa = 101325.0;  // the air pressure at the surface
  double gravity_m_s2 = 9.81;
};

// A DVL's sensor.yaml keys (Water Linked A50 class, four beams at beam_angle_deg from +z).
struct DvlSensorParams {
  double beam_angle_deg = 22.5;
  double beam_sigma_m_s = 0.01;  // white noise per beam
  double scale_error = 0.0;      // the instrument's stated scale factor error of all beams
  double range_min_m = 0.05;
  double range_max_m = 50.0;
};

// One sensor's sensor.yaml.
struct SensorInfo {
  std::string name;         // folder name: imu0, cam0, cam1, sonar0
  std::string sensor_type;  // imu | camera | sonar3d | pressure | dvl
  std::string comment;
  Pose T_BS;  // body <- sensor
  double rate_hz = 0.0;
  TimeNs time_offset_ns = 0;  // t_imu = t_sensor + offset (optional key time_offset_s)
  std::optional<CameraIntrinsics> camera;
  std::optional<ImuNoise> imu;
  std::optional<SonarGeometry> sonar;
  std::optional<PressureSensorParams> pressure;
  std::optional<DvlSensorParams> dvl;
};

// Everything a sequence folder says about its rig.
struct RigCalibration {
  SensorInfo imu0;
  std::optional<SensorInfo> cam0, cam1, sonar0;
  std::optional<SensorInfo> depth0;  // a pressure sensor
  std::optional<SensorInfo> dvl0;    // a Doppler velocity log
};

}  // namespace viso
