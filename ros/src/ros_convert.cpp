#include "ros_convert.h"

#include <cmath>
#include <cstring>

namespace viso::ros_node {

ros::Time to_ros_time(TimeNs t_ns) {
  if (t_ns < 0 || t_ns / 1000000000LL > 0xFFFFFFFFLL) return ros::Time(0, 0);
  return ros::Time(static_cast<uint32_t>(t_ns / 1000000000LL), static_cast<uint32_t>(t_ns % 1000000000LL));
}

TimeNs from_ros_time(const ros::Time& t) {
  return static_cast<TimeNs>(t.sec) * 1000000000LL + static_cast<TimeNs>(t.nsec);
}

nav_msgs::Odometry to_odometry(const filter::PoseOutput& pose, const std::string& world_frame,
                               const std::string& child_frame, double gyro_rate_variance) {
  nav_msgs::Odometry o;
  o.header.stamp = to_ros_time(pose.t_ns);
  o.header.frame_id = world_frame;
  o.child_frame_id = child_frame;
  const Quat q = pose.T_WI.quat();
  o.pose.pose.position.x = pose.T_WI.p.x();
  o.pose.pose.position.y = pose.T_WI.p.y();
  o.pose.pose.position.z = pose.T_WI.p.z();
  o.pose.pose.orientation.w = q.w();
  o.pose.pose.orientation.x = q.x();
  o.pose.pose.orientation.y = q.y();
  o.pose.pose.orientation.z = q.z();
  // The prediction's state order is [theta_W (0-2), p (3-5), v (6-8)]; ROS's is [p, theta].
  const int from[6] = {3, 4, 5, 0, 1, 2};
  for (size_t r = 0; r < 6; ++r)
    for (size_t c = 0; c < 6; ++c) o.pose.covariance[6 * r + c] = pose.cov(from[r], from[c]);
  const Mat3& R = pose.T_WI.R;
  const Vec3 v_I = R.transpose() * pose.v_IinW;
  const Mat3 P_v_I = R.transpose() * pose.cov.block<3, 3>(6, 6) * R;
  o.twist.twist.linear.x = v_I.x();
  o.twist.twist.linear.y = v_I.y();
  o.twist.twist.linear.z = v_I.z();
  o.twist.twist.angular.x = pose.w_I.x();
  o.twist.twist.angular.y = pose.w_I.y();
  o.twist.twist.angular.z = pose.w_I.z();
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c)
      o.twist.covariance[6 * r + c] = P_v_I(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    o.twist.covariance[6 * (r + 3) + r + 3] = gyro_rate_variance;
  }
  return o;
}

geometry_msgs::TransformStamped to_transform(const Pose& T_parent_child, TimeNs t_ns, const std::string& parent,
                                             const std::string& child) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = to_ros_time(t_ns);
  t.header.frame_id = parent;
  t.child_frame_id = child;
  const Quat q = T_parent_child.quat();
  t.transform.translation.x = T_parent_child.p.x();
  t.transform.translation.y = T_parent_child.p.y();
  t.transform.translation.z = T_parent_child.p.z();
  t.transform.rotation.w = q.w();
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  return t;
}

sensor_msgs::PointCloud2 to_cloud(const std::vector<map::MapVoxel>& voxels, TimeNs t_ns, const std::string& frame) {
  sensor_msgs::PointCloud2 c;
  c.header.stamp = to_ros_time(t_ns);
  c.header.frame_id = frame;
  c.height = 1;
  c.is_bigendian = false;
  c.is_dense = true;
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int k = 0; k < 4; ++k) {
    sensor_msgs::PointField f;
    f.name = names[k];
    f.offset = static_cast<uint32_t>(4 * k);
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    c.fields.push_back(f);
  }
  c.point_step = 16;
  c.width = 0;
  c.data.resize(voxels.size() * c.point_step);
  uint8_t* out = c.data.data();
  for (const map::MapVoxel& v : voxels) {
    if (!v.point_W.allFinite()) continue;
    const uint32_t rgb = (static_cast<uint32_t>(v.rgb[0]) << 16) | (static_cast<uint32_t>(v.rgb[1]) << 8) | v.rgb[2];
    const float xyz[3] = {v.point_W.x(), v.point_W.y(), v.point_W.z()};
    std::memcpy(out, xyz, 12);
    std::memcpy(out + 12, &rgb, 4);
    out += c.point_step;
    ++c.width;
  }
  c.data.resize(static_cast<size_t>(c.width) * c.point_step);
  c.row_step = c.width * c.point_step;
  return c;
}

diagnostic_msgs::DiagnosticStatus to_status(const Event& e, const std::string& description) {
  diagnostic_msgs::DiagnosticStatus s;
  s.name = std::string("viso: ") + event_kind_name(e.kind);
  s.hardware_id = "viso";
  s.message = description;
  switch (e.kind) {
    case EventKind::VisionLost:
    case EventKind::SonarLost:
    case EventKind::SonarWeakGeometry:
    case EventKind::SonarBias:
    case EventKind::SensorSilent:
    case EventKind::CalibrationFailed:
    case EventKind::DataGap:
    case EventKind::DataSkipped:
    case EventKind::DvlLost:
    case EventKind::DvlBeamGated:
    case EventKind::DepthScaleSuspect:
    case EventKind::StartWhileMoving: s.level = diagnostic_msgs::DiagnosticStatus::WARN; break;
    case EventKind::Diverged: s.level = diagnostic_msgs::DiagnosticStatus::ERROR; break;
    default: s.level = diagnostic_msgs::DiagnosticStatus::OK;
  }
  diagnostic_msgs::KeyValue t;
  t.key = "t_s";
  t.value = std::to_string(1e-9 * static_cast<double>(e.t_ns));
  s.values.push_back(t);
  return s;
}

}  // namespace viso::ros_node
