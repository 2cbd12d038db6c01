// `viso live --replay SEQ [--speed S] [--mavlink-out udp:HOST:PORT] --out DIR`, or live sensors:
// `viso live --mode sio --mavlink-in udp:IP:PORT --sonar-in udp:224.0.0.96:4747 --rig DIR ...`.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "viso/tools/commands.h"
#include "viso/tools/config_args.h"
#include "viso/tools/live_run.h"
#include "viso/tools/progress.h"

namespace viso::cli {

namespace {
// Set by SIGINT / SIGTERM: a live run ends cleanly, writing its outputs. The one process-wide
// flag of the command line (a signal handler can reach nothing else).
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

struct LiveArgs {
  std::string replay, out = "out/live", mode, mavlink_out, mavlink_in, sonar_in, sonar_ip, rig, record, dvl_in;
  std::vector<std::string> sensors;
  std::string camera, camera_right;
  bool camera_side_by_side = false;
  double camera_latency_ms = 0.0, camera_file_start_s = 0.0;
  std::string imu_message = "HIGHRES_IMU";
  double speed = 1.0, max_seconds = 0.0;
  ConfigArgs config;
  BagImportOptions bag;
  bool no_map = false, quiet = false;
};

void print_stats(const char* name, const TimingStats& t) {
  if (t.count() == 0) return;
  std::printf("  %-30s %7zu x  p50 %7.3f ms  p99 %7.3f ms  max %7.3f ms\n", name, t.count(), t.percentile_ms(50),
              t.p99_ms(), t.max_ms());
}

void print_summary(const LiveOptions& o, const LiveResult& r) {
  const auto& c = r.counts;
  std::printf("viso live: %s, %.1f s of data in %.1f s at --speed %g\n", r.mode.c_str(), r.sequence_s, r.wall_s,
              o.speed);
  std::printf("  %s\n", r.init_status.c_str());
  std::printf("  in: %llu IMU, %llu frames, %llu scans, %llu pressure, %llu DVL; fed: %llu, %llu, %llu, %llu, %llu\n",
              static_cast<unsigned long long>(c.imu_in), static_cast<unsigned long long>(c.frames_in),
              static_cast<unsigned long long>(c.scans_in), static_cast<unsigned long long>(c.pressure_in),
              static_cast<unsigned long long>(c.dvl_in), static_cast<unsigned long long>(c.imu_fed),
              static_cast<unsigned long long>(c.frames_fed), static_cast<unsigned long long>(c.scans_fed),
              static_cast<unsigned long long>(c.pressure_fed), static_cast<unsigned long long>(c.dvl_fed));
  std::printf(
      "  dropped: frames %llu (lag) %llu (queue) %llu (late), scans %llu / %llu / %llu, map %llu of %llu\n",
      static_cast<unsigned long long>(c.frames_dropped_lag), static_cast<unsigned long long>(c.frames_dropped_queue),
      static_cast<unsigned long long>(c.frames_dropped_late), static_cast<unsigned long long>(c.scans_dropped_lag),
      static_cast<unsigned long long>(c.scans_dropped_queue), static_cast<unsigned long long>(c.scans_dropped_late),
      static_cast<unsigned long long>(c.map_dropped), static_cast<unsigned long long>(c.map_done + c.map_dropped));
  print_stats("IMU arrival -> pose callback", r.latency_callback_ms);
  print_stats("IMU arrival -> ODOMETRY sent", r.latency_datagram_ms);
  if (r.odometry_sent > 0)
    std::printf("  ODOMETRY: %llu sent at %.2f Hz (set %.1f Hz), %llu heartbeats, %llu send errors\n",
                static_cast<unsigned long long>(r.odometry_sent), r.odometry_rate_hz, o.config.mavlink.rate_hz,
                static_cast<unsigned long long>(r.heartbeats_sent), static_cast<unsigned long long>(r.send_errors));
  print_stats("ODOMETRY period", r.odometry_period_ms);
  print_stats("estimator per frame or scan", r.estimator_ms);
  print_stats("map per image or scan", r.map_ms);
  if (r.stalled) std::printf("  STOPPED: the estimator fell %d IMU samples behind\n", o.config.live.imu_queue);
  for (const auto& w : r.warnings) std::printf("  %s\n", w.c_str());
  if (!o.record_dir.empty())
    std::printf(
        "  recorded to %s: %llu IMU, %llu frames, %llu scans, %llu pressure, %llu DVL; dropped %llu frames, %llu "
        "scans\n",
        o.record_dir.c_str(), static_cast<unsigned long long>(r.recorded.imu),
        static_cast<unsigned long long>(r.recorded.frames), static_cast<unsigned long long>(r.recorded.scans),
        static_cast<unsigned long long>(r.recorded.pressure), static_cast<unsigned long long>(r.recorded.dvl),
        static_cast<unsigned long long>(r.recorded.frames_dropped),
        static_cast<unsigned long long>(r.recorded.scans_dropped));
  std::printf("  outputs in %s: trajectory.txt, trajectory_imu.txt, live_report.json\n", o.out_dir.c_str());
}
}  // namespace

void register_live(CLI::App& app, ExitCode& rc) {
  auto a = std::make_shared<LiveArgs>();
  auto* cmd = app.add_subcommand("live", "Run the estimator in real time, the IMU-rate pose to the autopilot");
  cmd->add_option("--replay", a->replay, "sequence folder or ROS bag (with --rig) replayed against the wall clock");
  cmd->add_option("--imu-topic", a->bag.imu_topic, "bag replay: the sensor_msgs/Imu topic (default: the only one)");
  cmd->add_option("--cam0-topic", a->bag.cam0_topic, "bag replay: the left image topic");
  cmd->add_option("--cam1-topic", a->bag.cam1_topic, "bag replay: the right image topic");
  cmd->add_option("--sonar-topic", a->bag.sonar_topic, "bag replay: the sonar's sensor_msgs/PointCloud2 topic");
  cmd->add_option("--mavlink-in", a->mavlink_in, "live: the autopilot's IMU from udp:IP:PORT (the port to listen on)");
  cmd->add_option("--imu-message", a->imu_message, "live: HIGHRES_IMU, SCALED_IMU2 or RAW_IMU")->capture_default_str();
  cmd->add_option("--sonar-in", a->sonar_in,
                  "live: the Sonar 3D-15 on udp:IP:PORT (udp:224.0.0.96:4747 joins its group)");
  cmd->add_option("--sonar-ip", a->sonar_ip, "live: accept sonar datagrams only from this address");
  cmd->add_option("--dvl-in", a->dvl_in, "live: the DVL A50's JSON reports from tcp:HOST[:PORT] (port 16171)");
  cmd->add_option("--rig", a->rig, "live: folder with mav0/<sensor>/sensor.yaml for imu0, cam0, cam1, sonar0");
  cmd->add_option("--camera", a->camera,
                  "live: the stereo camera: /dev/videoN or an index, a GStreamer pipeline, or a video file");
  cmd->add_option("--camera-right", a->camera_right, "live: a second device for cam1");
  cmd->add_flag("--side-by-side", a->camera_side_by_side, "live: one source, cam0 left half, cam1 right half");
  cmd->add_option("--camera-latency-ms", a->camera_latency_ms, "live: exposure to arrival, subtracted from stamps")
      ->capture_default_str();
  cmd->add_option("--camera-file-start-s", a->camera_file_start_s,
                  "live: a video file's first frame this long after the first IMU sample")
      ->capture_default_str();
  cmd->add_option("--speed", a->speed, "replay speed (1 = real time)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-seconds", a->max_seconds, "stop after this much sensor time (0: all)");
  cmd->add_option("--mavlink-out", a->mavlink_out, "send ODOMETRY and HEARTBEAT to udp:HOST:PORT");
  cmd->add_option("--mode", a->mode, "viso, vio, sio or dr (IMU + depth + DVL; default from config)")
      ->check(CLI::IsMember({"viso", "vio", "sio", "dr"}));
  cmd->add_option("--sensors", a->sensors, "navigation sensors added to the mode: depth (depth0), dvl (dvl0)")
      ->delimiter(',')
      ->check(CLI::IsMember({"depth", "dvl"}));
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--record", a->record, "write everything received as a sequence folder DIR (viso run reads it)");
  add_config_options(cmd, &a->config);
  cmd->add_flag("--no-map", a->no_map, "do not build the dense map");
  cmd->add_flag("--quiet", a->quiet, "no progress line");
  cmd->callback([&rc, a]() {
    try {
      LiveOptions o;
      o.replay = a->replay;
      o.out_dir = a->out;
      o.speed = a->speed;
      o.max_seconds = a->max_seconds;
      o.config = load_config(a->config);
      if (!a->mode.empty()) o.config.run.mode = a->mode;
      for (const std::string& s : a->sensors) (s == "depth" ? o.config.run.use_depth : o.config.run.use_dvl) = true;
      if (!a->dvl_in.empty()) o.dvl_in = live::parse_dvl_endpoint(a->dvl_in);
      if (a->no_map) o.config.run.build_map = false;
      if (o.config.run.mode == "vio" || o.config.run.mode == "dr") o.config.run.build_map = false;
      if (!a->mavlink_out.empty()) o.mavlink_out = live::parse_udp_endpoint(a->mavlink_out);
      if (!a->mavlink_in.empty()) o.mavlink_in = live::parse_udp_endpoint(a->mavlink_in);
      if (!a->sonar_in.empty()) o.sonar_in = live::parse_udp_endpoint(a->sonar_in);
      if (a->replay.empty() == (a->mavlink_in.empty() && a->sonar_in.empty() && a->camera.empty()))
        throw std::invalid_argument("give either --replay SEQ or the live sources (--mavlink-in, --sonar-in, --rig)");
      o.sonar_ip = a->sonar_ip;
      o.imu_message = a->imu_message;
      o.rig = a->rig;
      o.record_dir = a->record;
      o.bag_topics = a->bag;
      o.camera = a->camera;
      o.camera_right = a->camera_right;
      o.camera_side_by_side = a->camera_side_by_side;
      o.camera_latency_ms = a->camera_latency_ms;
      o.camera_file_start_s = a->camera_file_start_s;
      g_stop = false;
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      o.stop_requested = [] { return g_stop.load(); };
      ProgressBar bar("viso live " + o.config.run.mode, !a->quiet);
      const LiveResult r = run_live(o, [&bar](double f, const std::string& s) { bar.update(f, s); });
      bar.finish();
      print_summary(o, r);
      rc.value = r.stalled ? 3 : (r.counts.imu_poses > 0 ? 0 : 2);
    } catch (const std::exception& e) {
      std::cerr << "viso live: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli
