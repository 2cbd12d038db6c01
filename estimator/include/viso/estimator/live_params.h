#pragma once
// Parameters of the live runtime (viso/live/runtime.h) and of the controller's pose feed
// (viso/live/odometry_feed.h), here so that SystemConfig holds them as its `live` and `mavlink`
// sections: one config file for a vehicle.
#include <string>
#include <vector>

namespace viso::live {

struct RuntimeParams {
  double max_lag_ms = 250.0;
  double max_wait_ms = 100.0;
  int imu_queue = 60000;
  int frame_queue = 4;
  int scan_queue = 8;
  int map_queue = 8;
  int pressure_queue = 64;
  int dvl_queue = 16;
  double dvl_max_wait_ms = 400.0;
  double source_timeout_ms = 1000.0;

  template <class V>
  void visit(V& v) {
    v("max_lag_ms", max_lag_ms, "a frame or scan starting later than this after its arrival is dropped [ms]");
    v("max_wait_ms", max_wait_ms, "longest wait for the other sources to pass a measurement's time [ms]");
    v("imu_queue", imu_queue, "IMU samples the estimator may fall behind by before the run stops");
    v("frame_queue", frame_queue, "stereo frames waiting (the oldest dropped beyond)");
    v("scan_queue", scan_queue, "sonar scans waiting (the oldest dropped beyond)");
    v("map_queue", map_queue, "map work waiting (new work dropped beyond)");
    v("pressure_queue", pressure_queue, "depth samples waiting (the oldest dropped beyond)");
    v("dvl_queue", dvl_queue, "DVL pings waiting (the oldest dropped beyond)");
    v("dvl_max_wait_ms", dvl_max_wait_ms,
      "longest wait for a live DVL to pass a measurement's time (its reports come a ping's processing late) [ms]");
    v("source_timeout_ms", source_timeout_ms,
      "a camera or sonar silent this long (IMU time) is reported and no longer waited for [ms]");
  }
};

struct OdometryParams {
  double rate_hz = 30.0;                                 // ODOMETRY messages per second (4-50)
  int system_id = 1;                                     // the vehicle's MAVLink system id (ArduSub: SYSID_THISMAV)
  int component_id = 197;                                // MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
  std::vector<double> R_VI_rpy_deg = {180.0, 0.0, 0.0};  // vehicle FRD <- IMU body: roll, pitch, yaw
  std::vector<double> p_IinV_m = {0.0, 0.0, 0.0};        // the IMU in the vehicle frame
  double gyro_rate_variance = 0.0;  // [rad^2/s^2] per axis for the rates' covariance (0: from sensor.yaml)

  template <class V>
  void visit(V& v) {
    v("rate_hz", rate_hz, "ODOMETRY messages per second (4-50)");
    v("system_id", system_id, "the vehicle's MAVLink system id");
    v("component_id", component_id, "this component's id (197: visual-inertial odometry)");
    v("R_VI_rpy_deg", R_VI_rpy_deg, "vehicle FRD <- IMU body rotation, roll pitch yaw [deg]");
    v("p_IinV_m", p_IinV_m, "IMU position in the vehicle frame [m]");
    v("gyro_rate_variance", gyro_rate_variance, "rate covariance per axis [rad^2/s^2] (0: from the IMU noise)");
  }
};

}  // namespace viso::live
