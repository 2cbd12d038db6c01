#pragma once
// The node's parameters (docs/ros.md, "Running"), read from its private namespace, and the rig
// they name.
#include <ros/node_handle.h>

#include <string>

#include "viso/core/calibration.h"

namespace viso::ros_node {

struct NodeParams {
  std::string rig, config, mode, out_dir = "viso_ros";
  std::string kalibr_camchain, kalibr_imu;
  double camera_rate_hz = 0.0;
  std::string imu_topic = "/imu0", cam0_topic = "/cam0/image_raw", cam1_topic = "/cam1/image_raw",
              sonar_topic = "/sonar0/points", pressure_topic = "/depth0/pressure", dvl_topic = "/dvl0/twist";
  std::string world_frame = "odom", body_frame = "base_link";
  double map_period_s = 2.0, path_period_s = 1.0, max_pair_offset_s = 0.005;
  int path_max_poses = 10000;
  bool publish_tf = true;
};

// Each parameter set on the server replaces its default.
NodeParams read_params(const ros::NodeHandle& private_nh);

// ~rig's sensor.yaml files, with the cameras (and the IMU, given ~kalibr_imu) replaced by
// Kalibr's where ~kalibr_camchain is set. InputError when neither is set, or Kalibr's cameras come
// without any IMU noise.
RigCalibration read_rig(const NodeParams& p);

}  // namespace viso::ros_node
