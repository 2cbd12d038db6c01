// viso_ros: the estimator as a ROS 1 node (docs/ros.md). The System runs under the live runtime
// (viso/live/runtime.h: the same threads, queues, bounded waits and counted drops as `viso
// live`); every subscribed message's bytes go through the checked decoder of bags
// (viso/tools/bag_messages.h) before anything is deserialised.
//
//   viso_ros _rig:=DIR [_config:=FILE] [_mode:=viso|vio|sio|dr] [_out_dir:=DIR]
//
// Subscribes (private parameters name them): ~imu_topic sensor_msgs/Imu; ~cam0_topic and
// ~cam1_topic sensor_msgs/Image or CompressedImage, paired by stamp; ~sonar_topic
// sensor_msgs/PointCloud2 in the sonar's frame; ~pressure_topic sensor_msgs/FluidPressure (with
// run.use_depth, the depth sensor of ~rig's depth0/sensor.yaml); ~dvl_topic
// geometry_msgs/TwistWithCovarianceStamped (with run.use_dvl, the DVL's velocity in the frame of
// ~rig's dvl0/sensor.yaml; the merge waits for its late stamps as for viso live's DVL). Publishes: odometry
// (nav_msgs/Odometry at IMU rate), /tf (world -> body at IMU rate; body -> cam0 and body -> sonar0 as estimated, at
// each update), path (nav_msgs/Path), map_cloud (sensor_msgs/PointCloud2, latched, every ~map_period_s), /diagnostics
// (the health events). ~save_map (std_srvs/Trigger) writes map.ot and the PLY files into ~out_dir, as shutdown does
// with the trajectories.
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Path.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>
#include <fstream>
#include <nlohmann/json.hpp>

#include "node_params.h"
#include "ros_convert.h"
#include "viso/core/errors.h"
#include "viso/estimator/system.h"
#include "viso/io/trajectory_io.h"
#include "viso/live/runtime.h"
#include "viso/tools/bag_messages.h"
#include "viso/tools/event_text.h"

namespace viso::ros_node {
namespace {

namespace fs = std::filesystem;

// A subscribed stream's counts.
struct StreamCounts {
  uint64_t messages = 0, wrong_type = 0, undecodable = 0, incomplete = 0, out_of_order = 0;
};

class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh, const NodeParams& p)
      : p_(p),
        config_(load_system_config(p.config)),
        rig_(read_rig(p)),
        pairer_(static_cast<TimeNs>(std::llround(p.max_pair_offset_s * 1e9))) {
    if (!p_.mode.empty()) config_.run.mode = p_.mode;
    if (!is_known_mode(config_.run.mode))
      throw InputError("viso_ros: ~mode must be viso, vio, sio or dr, got '" + config_.run.mode + "'");
    use_depth_ = config_.run.use_depth || mode_uses_depth_dvl(config_.run.mode);
    use_dvl_ = config_.run.use_dvl || mode_uses_depth_dvl(config_.run.mode);
    uses_camera_ = mode_uses_camera(config_.run.mode);
    uses_sonar_ = mode_uses_sonar(config_.run.mode);
    if (uses_camera_ && (!rig_.cam0 || !rig_.cam1))
      throw InputError("viso_ros: mode " + config_.run.mode + " needs cam0 and cam1 in the rig");
    if (uses_sonar_ && !rig_.sonar0)
      throw InputError("viso_ros: mode " + config_.run.mode + " needs sonar0/sensor.yaml in ~rig");
    if (!uses_camera_) config_.run.build_map = false;
    fs::create_directories(p_.out_dir);
    const ImuNoise n = rig_.imu0.imu.value_or(ImuNoise{});
    gyro_rate_variance_ =
        config_.mavlink.gyro_rate_variance > 0.0
            ? config_.mavlink.gyro_rate_variance
            : n.gyroscope_noise_density * n.gyroscope_noise_density * std::max(1.0, rig_.imu0.rate_hz);

    sys_ = std::make_unique<System>(config_, rig_);
    traj_ = std::make_unique<TumWriter>((fs::path(p_.out_dir) / "trajectory.txt").string(), false);
    traj_imu_ = std::make_unique<TumWriter>((fs::path(p_.out_dir) / "trajectory_imu.txt").string(), false);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odometry", 200);
    tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 200);
    path_pub_ = nh.advertise<nav_msgs::Path>("path", 2, true);
    map_pub_ = nh.advertise<sensor_msgs::PointCloud2>("map_cloud", 1, true);
    diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50);
    path_.header.frame_id = p_.world_frame;

    sys_->set_pose_sink([this](const StampedPose& pose, const Mat6&) { on_update_pose(pose); });
    sys_->set_event_callback([this](const Event& e) { publish_event(e); });
    rt_ = std::make_unique<live::Runtime>(*sys_, config_.live);
    rt_->set_event_callback([this](const Event& e) { publish_event(e); });
    rt_->expect(Sensor::Imu);
    if (uses_camera_) rt_->expect(Sensor::Stereo);
    if (uses_sonar_) rt_->expect(Sensor::Sonar);
    if (use_dvl_) rt_->expect(Sensor::Dvl);
    rt_->set_pose_callback([this](const filter::PoseOutput& pose, int64_t) { on_imu_pose(pose); });
    rt_->start();

    // The IMU has its own queue and thread, so that decoding an image never delays a pose.
    ros::NodeHandle imu_nh(nh);
    imu_nh.setCallbackQueue(&imu_queue_);
    subs_.push_back(subscribe(imu_nh, p_.imu_topic, 2000));
    if (use_depth_) subs_.push_back(subscribe(imu_nh, p_.pressure_topic, 200));  // slow, cheap
    if (use_dvl_) subs_.push_back(subscribe(imu_nh, p_.dvl_topic, 100));
    if (uses_camera_) {
      subs_.push_back(subscribe(nh, p_.cam0_topic, 50));
      subs_.push_back(subscribe(nh, p_.cam1_topic, 50));
    }
    if (uses_sonar_) subs_.push_back(subscribe(nh, p_.sonar_topic, 50));
    // The map's cloud and the save service wait for the map thread: a third queue and thread.
    ros::NodeHandle map_nh(nh), map_pnh(pnh);
    map_nh.setCallbackQueue(&map_queue_);
    map_pnh.setCallbackQueue(&map_queue_);
    save_srv_ = map_pnh.advertiseService("save_map", &Node::on_save_map, this);
    if (sys_->mapper())
      map_timer_ = map_nh.createWallTimer(ros::WallDuration(p_.map_period_s),
                                          [this](const ros::WallTimerEvent&) { publish_map(); });
    ROS_INFO("viso_ros: mode %s, IMU %s%s%s, out %s", config_.run.mode.c_str(), p_.imu_topic.c_str(),
             uses_camera_ ? (", cameras " + p_.cam0_topic + " " + p_.cam1_topic).c_str() : "",
             uses_sonar_ ? (", sonar " + p_.sonar_topic).c_str() : "", p_.out_dir.c_str());
  }

  ros::CallbackQueue& imu_queue() { return imu_queue_; }
  ros::CallbackQueue& map_queue() { return map_queue_; }

  // After ros::shutdown: what is queued is processed, then the trajectories and the map written.
  void finish() {
    for (auto& s : subs_) s.shutdown();
    rt_->finish();
    traj_->close();
    traj_imu_->close();
    if (auto* m = sys_->mapper()) {
      m->finish();
      m->export_all(p_.out_dir);
    }
    const live::RuntimeCounts c = rt_->counts();
    write_report(c);
    ROS_INFO("viso_ros: %s; %llu IMU, %llu frames, %llu scans in; %llu frames and %llu scans dropped",
             sys_->initialized() ? ("initialised: " + sys_->init_status()).c_str()
                                 : ("never initialised: " + sys_->init_status()).c_str(),
             static_cast<unsigned long long>(c.imu_in), static_cast<unsigned long long>(c.frames_in),
             static_cast<unsigned long long>(c.scans_in),
             static_cast<unsigned long long>(c.frames_dropped_lag + c.frames_dropped_queue + c.frames_dropped_late),
             static_cast<unsigned long long>(c.scans_dropped_lag + c.scans_dropped_queue + c.scans_dropped_late));
    for (const auto& [topic, k] : counts_)
      if (k.wrong_type + k.undecodable + k.incomplete + k.out_of_order > 0)
        ROS_WARN(
            "viso_ros: %s: %llu messages, %llu of another type, %llu undecodable, %llu incomplete, "
            "%llu out of order",
            topic.c_str(), static_cast<unsigned long long>(k.messages), static_cast<unsigned long long>(k.wrong_type),
            static_cast<unsigned long long>(k.undecodable), static_cast<unsigned long long>(k.incomplete),
            static_cast<unsigned long long>(k.out_of_order));
  }

 private:
  // ~out_dir/viso_ros_report.json: how it started, the runtime's counts, each topic's.
  void write_report(const live::RuntimeCounts& c) const {
    nlohmann::json j;
    j["mode"] = config_.run.mode;
    j["init_status"] = (sys_->initialized() ? "initialised: " : "never initialised: ") + sys_->init_status();
    j["counts"] = {{"imu_in", c.imu_in},
                   {"frames_in", c.frames_in},
                   {"scans_in", c.scans_in},
                   {"imu_fed", c.imu_fed},
                   {"frames_fed", c.frames_fed},
                   {"scans_fed", c.scans_fed},
                   {"frames_dropped", c.frames_dropped_lag + c.frames_dropped_queue + c.frames_dropped_late},
                   {"scans_dropped", c.scans_dropped_lag + c.scans_dropped_queue + c.scans_dropped_late},
                   {"pressure_in", c.pressure_in},
                   {"pressure_dropped", c.pressure_dropped},
                   {"dvl_in", c.dvl_in},
                   {"dvl_dropped", c.dvl_dropped},
                   {"imu_late", c.imu_late},
                   {"imu_poses", c.imu_poses},
                   {"map_done", c.map_done},
                   {"map_dropped", c.map_dropped}};
    for (const auto& [topic, k] : counts_)
      j["topics"][topic] = {{"messages", k.messages},
                            {"wrong_type", k.wrong_type},
                            {"undecodable", k.undecodable},
                            {"incomplete", k.incomplete},
                            {"out_of_order", k.out_of_order}};
    j["unpaired_images"] = unpaired_;
    const std::string path = (fs::path(p_.out_dir) / "viso_ros_report.json").string();
    std::ofstream f(path);
    f << j.dump(2) << "\n";
    if (!f) throw InputError(path + ": cannot write");
  }

  ros::Subscriber subscribe(ros::NodeHandle& nh, const std::string& topic, uint32_t queue) {
    counts_[topic];
    last_t_[topic] = 0;
    // The full event, for its connection header's type (a shared_ptr callback would get none).
    ros::SubscribeOptions so;
    so.initByFullCallbackType<const ros::MessageEvent<RawMessage const>&>(
        topic, queue, [this, topic](const ros::MessageEvent<RawMessage const>& ev) { on_message(topic, ev); });
    return nh.subscribe(so);
  }

  void on_message(const std::string& topic, const ros::MessageEvent<RawMessage const>& ev) {
    StreamCounts* k = &counts_.at(topic);  // each entry used by its topic's one thread
    ++k->messages;
    const auto& header = ev.getConnectionHeader();
    const auto type = header.find("type");
    const std::optional<bag::MessageKind> kind = type == header.end() ? std::nullopt : bag::kind_of(type->second);
    const bool is_imu = topic == p_.imu_topic, is_sonar = topic == p_.sonar_topic;
    const bool is_pressure = use_depth_ && topic == p_.pressure_topic;
    const bool is_dvl = use_dvl_ && topic == p_.dvl_topic;
    const bool right_kind =
        kind && (is_imu        ? *kind == bag::MessageKind::Imu
                 : is_sonar    ? *kind == bag::MessageKind::PointCloud2
                 : is_pressure ? *kind == bag::MessageKind::FluidPressure
                 : is_dvl      ? *kind == bag::MessageKind::Twist
                               : *kind == bag::MessageKind::Image || *kind == bag::MessageKind::CompressedImage);
    if (!right_kind) {
      if (k->wrong_type++ == 0)
        ROS_ERROR("viso_ros: %s carries %s, not a type this topic takes: its messages are dropped", topic.c_str(),
                  type == header.end() ? "no type" : type->second.c_str());
      return;
    }
    const std::vector<uint8_t>& bytes = ev.getMessage()->data;
    bag::DecodedMessage d;
    std::string why;
    if (!bag::decode_message(*kind, bytes.data(), bytes.size(), &d, &why)) {
      if (k->undecodable++ < 5) ROS_WARN("viso_ros: %s: a message dropped: %s", topic.c_str(), why.c_str());
      return;
    }
    TimeNs& last = last_t_.at(topic);
    if (d.header_stamp_ns <= last) {
      if (k->out_of_order++ < 5)
        ROS_WARN("viso_ros: %s: stamp %lld ns not after the last one (%lld ns): dropped", topic.c_str(),
                 static_cast<long long>(d.header_stamp_ns), static_cast<long long>(last));
      return;
    }
    last = d.header_stamp_ns;
    if (is_imu) {
      if (!d.imu_has_gyro || !d.imu_has_accel) {
        if (k->incomplete++ == 0)
          ROS_ERROR(
              "viso_ros: %s has no %s (covariance[0] = -1): the IMU topic must carry both; a driver that "
              "splits them needs its unite option (realsense2_camera: unite_imu_method)",
              topic.c_str(), d.imu_has_gyro ? "linear acceleration" : "angular velocity");
        return;
      }
      d.imu.t_ns = d.header_stamp_ns;
      latest_imu_t_ = d.imu.t_ns;
      rt_->push_imu(d.imu);
    } else if (is_pressure) {
      rt_->push_pressure(d.pressure);
    } else if (is_dvl) {
      rt_->push_dvl(d.dvl);
    } else if (is_sonar) {
      d.scan.t_ns = d.header_stamp_ns;
      d.scan.source = topic;
      rt_->push_scan(std::move(d.scan));
    } else {
      pairer_.add(
          topic == p_.cam1_topic ? 1 : 0, d.header_stamp_ns, d.image,
          [this](TimeNs t, cv::Mat& left, cv::Mat& right) {
            StereoFrame f;
            f.t_ns = f.t_right_ns = t;
            f.left = left, f.right = right;
            f.left_path = p_.cam0_topic, f.right_path = p_.cam1_topic;
            rt_->push_frame(std::move(f));
          },
          [this](int cam, TimeNs t) {
            if (unpaired_++ < 5)
              ROS_WARN("viso_ros: %s image at %lld ns has no partner within %.1f ms: dropped",
                       (cam ? p_.cam1_topic : p_.cam0_topic).c_str(), static_cast<long long>(t),
                       1e3 * p_.max_pair_offset_s);
          });
    }
  }

  // The IMU thread: odometry and the body's TF for every predicted pose.
  void on_imu_pose(const filter::PoseOutput& pose) {
    traj_imu_->write({pose.t_ns, pose.T_WI});
    odom_pub_.publish(to_odometry(pose, p_.world_frame, p_.body_frame, gyro_rate_variance_));
    if (p_.publish_tf) {
      tf2_msgs::TFMessage tf;
      tf.transforms.push_back(to_transform(pose.T_WI, pose.t_ns, p_.world_frame, p_.body_frame));
      tf_pub_.publish(tf);
    }
  }

  // The estimator thread: the update-rate pose, the path, and the extrinsics as estimated.
  void on_update_pose(const StampedPose& pose) {
    traj_->write(pose);
    geometry_msgs::PoseStamped ps;
    ps.header.stamp = to_ros_time(pose.t_ns);
    ps.header.frame_id = p_.world_frame;
    const geometry_msgs::TransformStamped t = to_transform(pose.T_WB, pose.t_ns, p_.world_frame, p_.body_frame);
    ps.pose.position.x = t.transform.translation.x;
    ps.pose.position.y = t.transform.translation.y;
    ps.pose.position.z = t.transform.translation.z;
    ps.pose.orientation = t.transform.rotation;
    path_.poses.push_back(ps);
    if (static_cast<int>(path_.poses.size()) > std::max(1, p_.path_max_poses)) path_.poses.erase(path_.poses.begin());
    const ros::WallTime now = ros::WallTime::now();
    if ((now - last_path_pub_).toSec() >= p_.path_period_s) {
      last_path_pub_ = now;
      path_.header.stamp = ps.header.stamp;
      path_pub_.publish(path_);
    }
    if (!p_.publish_tf) return;
    tf2_msgs::TFMessage tf;
    if (const auto* v = sys_->visual())
      tf.transforms.push_back(to_transform(v->msckf().T_IC(0), pose.t_ns, p_.body_frame, "cam0"));
    if (const auto* s = sys_->sonar())
      tf.transforms.push_back(to_transform(s->T_ISo(), pose.t_ns, p_.body_frame, "sonar0"));
    if (!tf.transforms.empty()) tf_pub_.publish(tf);
  }

  void publish_event(const Event& e) {
    diagnostic_msgs::DiagnosticArray a;
    a.header.stamp = ros::Time::now();
    a.status.push_back(to_status(e, describe(e)));
    diag_pub_.publish(a);
  }

  void publish_map() {
    sensor_msgs::PointCloud2 cloud;
    if (rt_->with_mapper([&](map::Mapper& m) { cloud = to_cloud(m.voxels(), latest_imu_t_, p_.world_frame); }))
      map_pub_.publish(cloud);
  }

  bool on_save_map(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    try {
      const bool built = rt_->with_mapper([&](map::Mapper& m) {
        m.finish();
        m.export_all(p_.out_dir);
      });
      res.success = built;
      res.message = built ? "map.ot, map_cloud.ply, map_mesh.ply written to " + p_.out_dir
                          : "no map: this mode or config builds none";
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  NodeParams p_;
  SystemConfig config_;
  RigCalibration rig_;
  bool uses_camera_ = true, uses_sonar_ = true, use_depth_ = false, use_dvl_ = false;
  double gyro_rate_variance_ = 0.0;
  std::unique_ptr<System> sys_;
  std::unique_ptr<TumWriter> traj_, traj_imu_;
  std::unique_ptr<live::Runtime> rt_;
  ros::CallbackQueue imu_queue_, map_queue_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher odom_pub_, tf_pub_, path_pub_, map_pub_, diag_pub_;
  ros::ServiceServer save_srv_;
  ros::WallTimer map_timer_;
  nav_msgs::Path path_;
  ros::WallTime last_path_pub_;
  bag::StereoPairer pairer_;
  int unpaired_ = 0;
  // One entry per subscribed topic, made before subscribing; each used by its topic's thread.
  std::map<std::string, StreamCounts> counts_;
  std::map<std::string, TimeNs> last_t_;
  std::atomic<TimeNs> latest_imu_t_{0};
};

}  // namespace
}  // namespace viso::ros_node

int main(int argc, char** argv) {
  ros::init(argc, argv, "viso");
  ros::NodeHandle nh, pnh("~");
  std::unique_ptr<viso::ros_node::Node> node;
  try {
    node = std::make_unique<viso::ros_node::Node>(nh, pnh, viso::ros_node::read_params(pnh));
  } catch (const std::exception& e) {
    ROS_FATAL("%s", e.what());
    return 2;
  }
  ros::AsyncSpinner imu_spinner(1, &node->imu_queue());
  ros::AsyncSpinner spinner(1);  // cameras and sonar: one thread (the stereo pairing)
  ros::AsyncSpinner map_spinner(1, &node->map_queue());
  imu_spinner.start();
  spinner.start();
  map_spinner.start();
  ros::waitForShutdown();
  imu_spinner.stop();
  spinner.stop();
  map_spinner.stop();
  try {
    node->finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "viso_ros: %s\n", e.what());
    return 1;
  }
  return 0;
}
