// The ROS node (ros/src/viso_ros.cpp): its message conversions, and the node itself against a real
// rosmaster, fed a bag by viso_ros_play, its /odometry recorded by this process.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ros/ros.h>

#include <sensor_msgs/Imu.h>
#include <std_srvs/Trigger.h>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "../common/process_temp_dir.h"
#include "node_params.h"
#include "ros_convert.h"
#include "viso/io/dataset.h"
#include "viso/io/kalibr.h"
#include "viso/io/sensor_yaml.h"
#include "viso/io/trajectory_io.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/bag_export.h"
#include "viso/tools/bag_import.h"
#include "viso/tools/bag_messages.h"
#include "viso/tools/eval_report.h"
#include "viso/tools/run.h"

namespace fs = std::filesystem;
using namespace viso;

namespace {

template <class M>
std::vector<uint8_t> serialise(const M& m) {
  std::vector<uint8_t> out(ros::serialization::serializationLength(m));
  ros::serialization::OStream os(out.data(), static_cast<uint32_t>(out.size()));
  ros::serialization::serialize(os, m);
  return out;
}

// A child process (execv), stopped with SIGINT then SIGKILL when still running at destruction.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv, const std::string& log_path) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) ::dup2(fd, 1), ::dup2(fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGINT);
      if (wait_for(5.0) < -1) {
        ::kill(pid_, SIGKILL);
        wait_for(5.0);
      }
    }
  }
  // The exit status; -1 for a signal, -2 while still running after timeout_s.
  int wait_for(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (std::chrono::steady_clock::now() > end) return -2;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  void interrupt() { ::kill(pid_, SIGINT); }
  bool running() {
    int status = 0;
    return !exited_ && ::waitpid(pid_, &status, WNOHANG) == 0;
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
};

int free_tcp_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t n = sizeof(a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(s);
  return ntohs(a.sin_port);
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_CASE("ros node: Odometry takes ROS's covariance order and the twist in the body frame", "[ros]") {
  filter::PoseOutput p;
  p.t_ns = 1700000000123456789LL;
  p.T_WI = Pose(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix(), Vec3(1, 2, 3));
  p.v_IinW = Vec3(1.0, 0.0, 0.5);
  p.w_I = Vec3(0.1, -0.2, 0.3);
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < 9; ++c) p.cov(r, c) = 10 * r + c;  // each entry names its place
  const nav_msgs::Odometry o = ros_node::to_odometry(p, "odom", "base_link", 4e-6);
  CHECK(o.header.stamp.sec == 1700000000u);
  CHECK(o.header.stamp.nsec == 123456789u);
  CHECK(o.header.frame_id == "odom");
  CHECK(o.child_frame_id == "base_link");
  CHECK(o.pose.pose.position.y == 2.0);
  CHECK(o.pose.pose.orientation.z == Approx(std::sqrt(0.5)));
  CHECK(o.pose.pose.orientation.w == Approx(std::sqrt(0.5)));
  // ROS: (x y z rx ry rz); the state: (theta p v). x-x is state (3,3), rx-rx (0,0), x-rx (3,0).
  CHECK(o.pose.covariance[0] == 33);
  CHECK(o.pose.covariance[21] == 0);
  CHECK(o.pose.covariance[3] == 30);
  CHECK(o.pose.covariance[18] == 3);
  CHECK(o.pose.covariance[35] == 22);
  // Yaw 90 deg: world x is body -y.
  CHECK(o.twist.twist.linear.x == Approx(0.0).margin(1e-12));
  CHECK(o.twist.twist.linear.y == Approx(-1.0));
  CHECK(o.twist.twist.linear.z == Approx(0.5));
  CHECK(o.twist.twist.angular.z == 0.3);
  // R^T P_vv R for a yaw of 90 deg: body x is world y, body y is world -x.
  CHECK(o.twist.covariance[0] == Approx(77));   // (vy, vy) of the world
  CHECK(o.twist.covariance[7] == Approx(66));   // (vx, vx)
  CHECK(o.twist.covariance[1] == Approx(-76));  // (vy, -vx)
  CHECK(o.twist.covariance[14] == Approx(88));  // z
  CHECK(o.twist.covariance[21] == 4e-6);
  CHECK(o.twist.covariance[3] == 0);
}

TEST_CASE("ros node: a message's bytes pass through RawMessage unchanged", "[ros]") {
  sensor_msgs::Imu m;
  m.header.stamp = ros::Time(12, 34);
  m.header.frame_id = "imu";
  m.angular_velocity.x = 0.25;
  m.linear_acceleration.z = 9.81;
  const std::vector<uint8_t> bytes = serialise(m);
  ros_node::RawMessage raw;
  ros::serialization::IStream is(const_cast<uint8_t*>(bytes.data()), static_cast<uint32_t>(bytes.size()));
  ros::serialization::deserialize(is, raw);
  CHECK(raw.data == bytes);
  CHECK(serialise(raw) == bytes);
  // And the checked decoder reads them as the node does.
  bag::DecodedMessage d;
  std::string why;
  REQUIRE(bag::decode_message(bag::MessageKind::Imu, raw.data.data(), raw.data.size(), &d, &why));
  CHECK(d.header_stamp_ns == 12000000034LL);
  CHECK(d.imu.gyro_radps.x() == 0.25);
  CHECK(d.imu.accel_mps2.z() == 9.81);
}

TEST_CASE("ros node: the map's voxels as PointCloud2 read back through the checked cloud decoder", "[ros]") {
  std::vector<map::MapVoxel> vox(3);
  vox[0].point_W = Eigen::Vector3f(1.5f, -2.0f, 0.25f), vox[0].rgb = {255, 128, 1};
  vox[1].point_W = Eigen::Vector3f(NAN, 0.0f, 0.0f);  // dropped
  vox[2].point_W = Eigen::Vector3f(-3.0f, 4.0f, 5.0f), vox[2].rgb = {0, 0, 0};
  const sensor_msgs::PointCloud2 c = ros_node::to_cloud(vox, 5000000000LL, "odom");
  CHECK(c.width == 2);
  CHECK(c.row_step == 32);
  CHECK(c.data.size() == 32);
  uint32_t rgb = 0;
  std::memcpy(&rgb, &c.data[12], 4);
  CHECK(rgb == 0xFF8001u);
  const std::vector<uint8_t> bytes = serialise(c);
  bag::DecodedMessage d;
  std::string why;
  REQUIRE(bag::decode_message(bag::MessageKind::PointCloud2, bytes.data(), bytes.size(), &d, &why));
  REQUIRE(d.scan.points_So_m.size() == 2);
  CHECK(d.scan.points_So_m[0].x() == 1.5f);
  CHECK(d.scan.points_So_m[1].z() == 5.0f);
  CHECK(d.header_stamp_ns == 5000000000LL);
}

TEST_CASE("ros node: the rig from ~rig, Kalibr's files, or both", "[ros]") {
  const std::string kalibr = std::string(VISO_SOURCE_DIR) + "/tests/io/data/kalibr_euroc";
  const KalibrRig k = read_kalibr(kalibr + "/camchain-imucam.yaml", kalibr + "/imu.yaml");
  ros_node::NodeParams p;
  CHECK_THROWS_WITH(ros_node::read_rig(p), Catch::Contains("no calibration"));
  p.kalibr_camchain = kalibr + "/camchain-imucam.yaml";
  CHECK_THROWS_WITH(ros_node::read_rig(p), Catch::Contains("no IMU noise"));
  p.kalibr_imu = kalibr + "/imu.yaml";
  const RigCalibration a = ros_node::read_rig(p);
  REQUIRE(a.cam0);
  REQUIRE(a.cam1);
  CHECK(a.cam1->T_BS.p == k.cam1->T_BS.p);
  CHECK(a.imu0.imu->gyroscope_noise_density == k.imu0->imu->gyroscope_noise_density);
  CHECK_FALSE(a.sonar0);
  // A rig folder adds the sonar; Kalibr's cameras replace the folder's.
  viso_test::ScopedTempDir dir("ros_rig");
  SensorInfo imu = *k.imu0, cam = k.cam0, sonar;
  imu.name = "imu0";
  cam.T_BS.p = Vec3(9, 9, 9);
  sonar.name = "sonar0";
  sonar.sensor_type = "sonar3d";
  sonar.rate_hz = 5;
  sonar.T_BS.p = Vec3(0.1, 0.0, -0.2);
  sonar.sonar = SonarGeometry{};
  for (const SensorInfo* s : {&imu, &cam, &sonar}) {
    fs::create_directories(dir.dir + "/" + s->name);
    write_sensor_yaml(dir.dir + "/" + s->name + "/sensor.yaml", *s);
  }
  p.rig = dir.dir;
  const RigCalibration b = ros_node::read_rig(p);
  REQUIRE(b.sonar0);
  CHECK(b.sonar0->T_BS.p.z() == Approx(-0.2));
  CHECK(b.cam0->T_BS.p == k.cam0.T_BS.p);
  p.kalibr_camchain.clear();
  CHECK(ros_node::read_rig(p).cam0->T_BS.p.x() == Approx(9.0));
}

TEST_CASE("ros node on a real rosmaster: a VISO bag with depth and DVL played in real time gives viso run's trajectory",
          "[ros][integration]") {
  const fs::path dir = viso_test::process_temp_dir() / "ros_node";
  fs::remove_all(dir);
  fs::create_directories(dir);
  sim::SimConfig c = sim::make_preset("tank_normal");
  c.duration_s = 8.0;
  c.seed = 3;
  c.depth.enabled = true;  // the depth sensor too, on /depth0/pressure
  c.dvl.enabled = true;    // and the DVL, on /dvl0/twist
  const std::string seq = (dir / "seq").string();
  sim::simulate_sequence(c, seq);
  // Queues and waits that a loaded machine cannot overrun: the comparison is of what the node
  // computes, not of this machine's speed (drops are counted and checked below).
  const std::string config = (dir / "config.yaml").string();
  {
    std::ofstream f(config);
    f << "run:\n  use_depth: true\n  use_dvl: true\n"
      << "live:\n  max_wait_ms: 1000\n  max_lag_ms: 5000\n  frame_queue: 100\n  scan_queue: 100\n  map_queue: 100\n";
  }
  BagExportOptions eo;
  eo.seq_dir = seq;
  eo.bag_path = (dir / "rec.bag").string();
  eo.compressed_images = true;  // PNG: the node's CompressedImage path, and a smaller bag
  export_bag(eo);
  // viso run on the bag imported back: what the node is given (a twist carries the DVL's
  // velocity, not its beams), with the simulation's ground truth beside it.
  BagImportOptions io;
  io.bag_path = eo.bag_path;
  io.out_dir = (dir / "imported").string();
  io.calib_dir = seq;
  REQUIRE(import_bag(io).missing_sensor_yaml.empty());
  fs::copy(seq + "/mav0/state_groundtruth_estimate0", io.out_dir + "/mav0/state_groundtruth_estimate0");
  RunOptions ro;
  ro.sequence = io.out_dir;
  ro.out_dir = (dir / "run").string();
  ro.config = load_system_config(config);
  ro.plots = false;
  ro.write_map = false;
  const RunResult offline = run_sequence(ro);
  REQUIRE(offline.accuracy);
  const nlohmann::json run_rep = nlohmann::json::parse(read_text(ro.out_dir + "/report.json"));
  const long long pings = run_rep["counts"]["dvl_pings"].get<long long>();
  CHECK(run_rep["counts"]["dvl_updates"].get<long long>() > 50);

  const int port = free_tcp_port();
  const std::string master = "http://127.0.0.1:" + std::to_string(port);
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  ::setenv("ROS_IP", "127.0.0.1", 1);
  ::setenv("ROS_HOME", (dir / "ros_home").c_str(), 1);
  Child rosmaster({"rosmaster", "--core", "-p", std::to_string(port)}, (dir / "rosmaster.log").string());
  int argc = 1;
  char name[] = "test_ros";
  char* argv[] = {name, nullptr};
  ros::init(argc, argv, "viso_test_recorder", ros::init_options::NoSigintHandler);
  for (int k = 0; k < 100 && !ros::master::check(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(ros::master::check());

  const std::string out = (dir / "node").string();
  Child node({VISO_ROS_NODE, "_rig:=" + seq, "_config:=" + config, "_out_dir:=" + out, "_map_period_s:=1.0",
              "_cam0_topic:=/cam0/image_raw/compressed", "_cam1_topic:=/cam1/image_raw/compressed"},
             (dir / "node.log").string());
  ros::NodeHandle nh;
  std::mutex m;
  Trajectory odometry;
  long long odometry_messages = 0;
  bool child_frame_ok = true;
  ros::Subscriber odo = nh.subscribe<nav_msgs::Odometry>("/odometry", 5000, [&](const nav_msgs::OdometryConstPtr& o) {
    std::lock_guard<std::mutex> l(m);
    ++odometry_messages;
    child_frame_ok = child_frame_ok && o->header.frame_id == "odom" && o->child_frame_id == "base_link";
    const auto& q = o->pose.pose.orientation;
    const auto& p = o->pose.pose.position;
    odometry.poses.push_back(
        {ros_node::from_ros_time(o->header.stamp), Pose(Quat(q.w, q.x, q.y, q.z), Vec3(p.x, p.y, p.z))});
  });
  size_t map_points = 0;
  ros::Subscriber cloud =
      nh.subscribe<sensor_msgs::PointCloud2>("/map_cloud", 2, [&](const sensor_msgs::PointCloud2ConstPtr& pc) {
        std::lock_guard<std::mutex> l(m);
        map_points = pc->width * pc->height;
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  // The player waits for the node's subscriptions, then plays the bag in real time.
  Child play({VISO_ROS_PLAY, eo.bag_path, "--wait-s", "30"}, (dir / "play.log").string());
  INFO("logs in " << dir.string());
  REQUIRE(play.wait_for(120.0) == 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the last map cloud
  // The save service writes the map mid-run.
  std_srvs::Trigger save;
  REQUIRE(ros::service::waitForService("/viso/save_map", 5000));
  REQUIRE(ros::service::call("/viso/save_map", save));
  INFO("save_map: " << save.response.message);
  CHECK(save.response.success);
  CHECK(fs::file_size(out + "/map.ot") > 1000);
  node.interrupt();
  REQUIRE(node.wait_for(60.0) == 0);
  spinner.stop();
  ros::shutdown();

  const nlohmann::json rep = nlohmann::json::parse(read_text(out + "/viso_ros_report.json"));
  INFO(rep.dump(1));
  REQUIRE(rep["init_status"].get<std::string>().rfind("initialised", 0) == 0);
  CHECK(rep["counts"]["frames_in"] == 160);
  CHECK(rep["counts"]["scans_in"] == 40);
  CHECK(rep["counts"]["imu_in"] == 1601);
  CHECK(rep["counts"]["frames_dropped"] == 0);
  CHECK(rep["counts"]["scans_dropped"] == 0);
  CHECK(rep["counts"]["pressure_in"] == 400);
  CHECK(rep["counts"]["pressure_dropped"] == 0);
  // Every ping the bag holds reached the runtime (viso run's count stops at the last one the IMU
  // passed).
  CHECK(rep["counts"]["dvl_in"] == rep["topics"]["/dvl0/twist"]["messages"]);
  CHECK(rep["counts"]["dvl_in"].get<long long>() >= pings);
  CHECK(rep["counts"]["dvl_dropped"] == 0);
  CHECK(rep["topics"]["/cam0/image_raw/compressed"]["undecodable"] == 0);
  // The node's update-rate trajectory is viso run's: the runtime's merge puts the five topics'
  // messages, arriving over five connections, back in stamp order (none was later than
  // max_wait_ms), and every message's bytes are the bag's.
  const Trajectory node_traj = read_tum(out + "/trajectory.txt");
  const Trajectory run_traj = read_tum(ro.out_dir + "/trajectory.txt");
  REQUIRE(node_traj.size() == run_traj.size());
  double max_d = 0.0;
  for (size_t i = 0; i < node_traj.size(); ++i) {
    REQUIRE(node_traj.poses[i].t_ns == run_traj.poses[i].t_ns);
    max_d = std::max(max_d, (node_traj.poses[i].T_WB.p - run_traj.poses[i].T_WB.p).norm());
  }
  CHECK(max_d == 0.0);
  // The IMU-rate odometry against the ground truth, evaluated as viso run evaluates its estimate.
  std::lock_guard<std::mutex> l(m);
  CHECK(child_frame_ok);
  CHECK(odometry_messages == rep["counts"]["imu_poses"].get<long long>());
  Trajectory gt;
  int skipped = 0;
  for (const auto& g : read_groundtruth_csv(seq + "/mav0/state_groundtruth_estimate0/data.csv", nullptr, &skipped))
    gt.poses.push_back({g.t_ns, g.T_WI});
  eval::EvalParams ep;
  ep.align = "posyaw";
  ep.max_dt_s = 0.02;
  const eval::MethodResult odo_acc = eval::evaluate(gt, odometry, "odometry", ep);
  INFO("odometry: " << odometry_messages << " messages, ATE " << odo_acc.ate.trans.rmse << " m; viso run "
                    << offline.accuracy->ate.trans.rmse << " m");
  CHECK(odo_acc.ate.trans.rmse < 0.03);  // the bound of viso run's VISO pipeline test
  CHECK(offline.accuracy->ate.trans.rmse < 0.03);
  CHECK(map_points > 1000);
}
