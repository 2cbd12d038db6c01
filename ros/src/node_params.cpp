#include "node_params.h"

#include "viso/core/errors.h"
#include "viso/io/kalibr.h"
#include "viso/io/sensor_yaml.h"

namespace viso::ros_node {

NodeParams read_params(const ros::NodeHandle& pnh) {
  NodeParams p;
  pnh.param("rig", p.rig, p.rig);
  pnh.param("config", p.config, p.config);
  pnh.param("mode", p.mode, p.mode);
  pnh.param("out_dir", p.out_dir, p.out_dir);
  pnh.param("kalibr_camchain", p.kalibr_camchain, p.kalibr_camchain);
  pnh.param("kalibr_imu", p.kalibr_imu, p.kalibr_imu);
  pnh.param("camera_rate_hz", p.camera_rate_hz, p.camera_rate_hz);
  pnh.param("imu_topic", p.imu_topic, p.imu_topic);
  pnh.param("cam0_topic", p.cam0_topic, p.cam0_topic);
  pnh.param("cam1_topic", p.cam1_topic, p.cam1_topic);
  pnh.param("sonar_topic", p.sonar_topic, p.sonar_topic);
  pnh.param("pressure_topic", p.pressure_topic, p.pressure_topic);
  pnh.param("dvl_topic", p.dvl_topic, p.dvl_topic);
  pnh.param("world_frame", p.world_frame, p.world_frame);
  pnh.param("body_frame", p.body_frame, p.body_frame);
  pnh.param("map_period_s", p.map_period_s, p.map_period_s);
  pnh.param("path_period_s", p.path_period_s, p.path_period_s);
  pnh.param("max_pair_offset_s", p.max_pair_offset_s, p.max_pair_offset_s);
  pnh.param("path_max_poses", p.path_max_poses, p.path_max_poses);
  pnh.param("publish_tf", p.publish_tf, p.publish_tf);
  return p;
}

RigCalibration read_rig(const NodeParams& p) {
  if (p.rig.empty() && p.kalibr_camchain.empty())
    throw InputError("viso_ros: no calibration: set ~rig (a folder of <sensor>/sensor.yaml) or ~kalibr_camchain");
  RigCalibration rig;
  if (!p.rig.empty()) rig = read_rig_dir(p.rig);
  if (!p.kalibr_camchain.empty()) {
    const KalibrRig k = read_kalibr(p.kalibr_camchain, p.kalibr_imu, p.camera_rate_hz);
    rig.cam0 = k.cam0;
    rig.cam1 = k.cam1;
    if (k.imu0) rig.imu0 = *k.imu0;
    if (p.rig.empty() && !k.imu0)
      throw InputError("viso_ros: ~kalibr_camchain without ~kalibr_imu or ~rig gives no IMU noise");
  }
  return rig;
}

}  // namespace viso::ros_node
