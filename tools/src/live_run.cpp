#include "viso/tools/live_run.h"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>

#include "viso/core/errors.h"
#include "viso/core/text.h"
#include "viso/estimator/system.h"
#include "viso/io/sensor_yaml.h"
#include "viso/io/trajectory_io.h"
#include "viso/live/camera_capture.h"
#include "viso/live/mavlink_input.h"
#include "viso/live/odometry_feed.h"
#include "viso/live/replay.h"
#include "viso/live/sonar_udp.h"
#include "viso/tools/bag_replay.h"
#include "viso/tools/event_text.h"
#include "viso/tools/sequence_reader.h"
#include "viso/tools/timing_json.h"

namespace viso {
namespace fs = std::filesystem;

namespace {

void write_report(const LiveOptions& opt, const LiveResult& r, const std::string& path) {
  const auto& c = r.counts;
  nlohmann::json j;
  j["mode"] = r.mode;
  j["replay"] = opt.replay;
  j["speed"] = opt.speed;
  j["sequence_s"] = r.sequence_s;
  j["wall_s"] = r.wall_s;
  j["init_status"] = r.init_status;
  j["stalled"] = r.stalled;
  j["warnings"] = r.warnings;
  j["counts"] = {{"imu_in", c.imu_in},
                 {"frames_in", c.frames_in},
                 {"scans_in", c.scans_in},
                 {"imu_fed", c.imu_fed},
                 {"frames_fed", c.frames_fed},
                 {"scans_fed", c.scans_fed},
                 {"frames_dropped_queue", c.frames_dropped_queue},
                 {"scans_dropped_queue", c.scans_dropped_queue},
                 {"frames_dropped_lag", c.frames_dropped_lag},
                 {"scans_dropped_lag", c.scans_dropped_lag},
                 {"frames_dropped_late", c.frames_dropped_late},
                 {"scans_dropped_late", c.scans_dropped_late},
                 {"imu_late", c.imu_late},
                 {"pressure_in", c.pressure_in},
                 {"pressure_fed", c.pressure_fed},
                 {"pressure_dropped", c.pressure_dropped},
                 {"dvl_in", c.dvl_in},
                 {"dvl_fed", c.dvl_fed},
                 {"dvl_dropped", c.dvl_dropped},
                 {"imu_poses", c.imu_poses},
                 {"map_done", c.map_done},
                 {"map_dropped", c.map_dropped},
                 {"poses", r.poses}};
  j["latency"] = {{"callback", timing_json(r.latency_callback_ms)}, {"datagram", timing_json(r.latency_datagram_ms)}};
  j["mavlink"] = {{"odometry_sent", r.odometry_sent},
                  {"heartbeats_sent", r.heartbeats_sent},
                  {"send_errors", r.send_errors},
                  {"odometry_rate_hz", r.odometry_rate_hz},
                  {"odometry_rate_set_hz", opt.config.mavlink.rate_hz},
                  {"period", timing_json(r.odometry_period_ms)}};
  if (!opt.record_dir.empty()) {
    const auto& k = r.recorded;
    j["record"] = {{"dir", opt.record_dir},
                   {"imu", k.imu},
                   {"frames", k.frames},
                   {"scans", k.scans},
                   {"pressure", k.pressure},
                   {"dvl", k.dvl},
                   {"frames_dropped", k.frames_dropped},
                   {"scans_dropped", k.scans_dropped},
                   {"write_errors", k.write_errors}};
  }
  j["timing"] = {{"estimator_per_measurement", timing_json(r.estimator_ms)}, {"map_per_item", timing_json(r.map_ms)}};
  std::ofstream f(path);
  f << j.dump(2) << "\n";
  if (!f) throw InputError(path + ": cannot write");
}

}  // namespace

LiveResult run_live(const LiveOptions& opt, const std::function<void(double, const std::string&)>& progress) {
  LiveResult r;
  r.mode = opt.config.run.mode;
  if (!is_known_mode(r.mode)) throw InputError("live: mode must be viso, vio, sio or dr, got '" + r.mode + "'");
  const bool use_depth = opt.config.run.use_depth || mode_uses_depth_dvl(r.mode);
  const bool use_dvl = opt.config.run.use_dvl || mode_uses_depth_dvl(r.mode);
  const bool uses_camera = mode_uses_camera(r.mode), uses_sonar = mode_uses_sonar(r.mode);
  const bool replaying = !opt.replay.empty();
  if (!replaying) {
    if (!opt.mavlink_in) throw InputError("live: --mavlink-in udp:IP:PORT is the IMU of a live run");
    if (uses_camera && opt.camera.empty())
      throw InputError("live: --mode " + r.mode + " needs --camera (a device, a GStreamer pipeline or a video file)");
    if (uses_sonar && !opt.sonar_in)
      throw InputError("live: --mode " + r.mode + " needs --sonar-in udp:IP:PORT (the Sonar 3D-15)");
    if (opt.rig.empty()) throw InputError("live: --rig DIR gives the live sensors' sensor.yaml files");
    if (use_dvl && !opt.dvl_in)
      throw InputError("live: " + std::string(mode_uses_depth_dvl(r.mode) ? "--mode dr" : "--sensors dvl") +
                       " needs --dvl-in tcp:HOST[:PORT] (the DVL A50)");
  }
  if (replaying && opt.dvl_in) throw InputError("live: --dvl-in is a live source; a replay reads dvl0 from its data");
  fs::create_directories(opt.out_dir);

  std::unique_ptr<live::ReplaySource> replay;
  const bool bag = replaying && is_bag_file(opt.replay);
  if (bag && opt.rig.empty())
    throw InputError("live: " + opt.replay + " is a ROS bag, which holds no calibration: give --rig DIR");
  std::mutex events_mutex;  // the replay's reader threads report data events
  int reader_events = 0;
  if (replaying) {
    live::ReplayOptions ro;
    ro.speed = opt.speed;
    ro.max_seconds = opt.max_seconds;
    ro.use_cameras = uses_camera || opt.config.run.build_map;
    ro.use_sonar = uses_sonar;
    ro.reader = sequence_reader_options();
    ro.reader.decode_ahead_frames = std::max(opt.config.run.decode_ahead_frames, 1);
    ro.reader.decode_threads = std::max(opt.config.run.decode_threads, 1);
    ro.reader.grey_images = !opt.config.run.build_map && opt.config.calib.sonar_extrinsic_known;
    ro.reader.grey_copies = !ro.reader.grey_images && uses_camera;
    ro.reader.use_depth = use_depth;
    ro.reader.use_dvl = use_dvl;
    auto on_event = [&](const Event& e) {
      std::lock_guard<std::mutex> l(events_mutex);
      if (++reader_events <= 20) r.warnings.push_back("replay: " + describe(e));
    };
    if (bag) {
      BagImportOptions b = opt.bag_topics;
      b.bag_path = opt.replay;
      replay = open_bag_replay(b, read_rig_dir(opt.rig), ro, on_event);
    } else {
      replay = std::make_unique<live::Replay>(opt.replay, ro, on_event);
    }
  }
  const RigCalibration rig = replaying ? replay->rig() : read_rig_dir(opt.rig);
  SystemConfig config = opt.config;
  const bool live_camera = !replaying && !opt.camera.empty();
  if (!replaying && !live_camera) config.run.build_map = false;  // the map colours from the camera's images
  if (live_camera && (!rig.cam0 || !rig.cam1))
    throw InputError("live: --camera needs cam0 and cam1 in the rig (" + opt.rig + ")");

  System sys(config, rig);
  const fs::path out(opt.out_dir);
  TumWriter traj_file((out / "trajectory.txt").string(), false);
  TumWriter imu_file((out / "trajectory_imu.txt").string(), false);
  sys.set_pose_sink([&](const StampedPose& p, const Mat6&) {
    traj_file.write(p);
    ++r.poses;
  });

  std::unique_ptr<live::MavlinkOdometryOutput> feed;
  if (opt.mavlink_out) {
    live::OdometryParams mp = config.mavlink;
    if (!(mp.gyro_rate_variance > 0.0)) {
      const ImuNoise n = rig.imu0.imu.value_or(ImuNoise{});
      mp.gyro_rate_variance = n.gyroscope_noise_density * n.gyroscope_noise_density * std::max(1.0, rig.imu0.rate_hz);
    }
    feed = std::make_unique<live::MavlinkOdometryOutput>(mp, *opt.mavlink_out, uses_camera, uses_sonar);
  }
  sys.set_event_callback([&](const Event& e) {
    if (feed) feed->on_event(e);
  });

  std::unique_ptr<live::Recorder> recorder;
  if (!opt.record_dir.empty()) {
    recorder = std::make_unique<live::Recorder>(
        opt.record_dir, rig, replaying && !bag ? opt.replay : opt.rig, uses_camera || config.run.build_map, uses_sonar,
        !replaying || (use_depth && rig.depth0), replaying ? use_dvl && rig.dvl0 : opt.dvl_in.has_value());
  }
  live::Runtime rt(sys, config.live);
  rt.set_recorder(recorder.get());
  int runtime_events = 0;
  rt.set_event_callback([&](const Event& e) {
    if (feed) feed->on_event(e);
    std::lock_guard<std::mutex> l(events_mutex);
    if (++runtime_events <= 20) r.warnings.push_back("runtime: " + describe(e));
  });
  if (replaying) {
    for (Sensor s : replay->sensors()) rt.expect(s);
  } else {
    rt.expect(Sensor::Imu);
    if (uses_sonar) rt.expect(Sensor::Sonar);
    if (live_camera) rt.expect(Sensor::Stereo);
    if (opt.dvl_in) rt.expect(Sensor::Dvl);
  }
  int64_t last_sent_ns = -1, first_sent_ns = -1;
  rt.set_pose_callback([&](const filter::PoseOutput& pose, int64_t arrival_ns) {
    r.latency_callback_ms.add_ms(1e-6 * static_cast<double>(live::Runtime::now_ns() - arrival_ns));
    if (feed && feed->on_pose(pose, live::Runtime::now_ns())) {
      const int64_t sent = live::Runtime::now_ns();
      r.latency_datagram_ms.add_ms(1e-6 * static_cast<double>(sent - arrival_ns));
      if (last_sent_ns >= 0) r.odometry_period_ms.add_ms(1e-6 * static_cast<double>(sent - last_sent_ns));
      if (first_sent_ns < 0) first_sent_ns = sent;
      last_sent_ns = sent;
    }
    imu_file.write({pose.t_ns, pose.T_WI});
  });
  const int64_t wall0 = live::Runtime::now_ns();
  rt.start();
  // Declared before the sources, whose threads use them until the sources are destroyed.
  TimeNs t_first = -1, t_last = -1;
  std::mutex t_mutex;
  std::unique_ptr<live::MavlinkInputSource> imu_in;
  std::unique_ptr<live::SonarUdpSource> sonar_in;
  std::unique_ptr<live::CameraCapture> camera;
  std::unique_ptr<live::DvlA50Source> dvl_in;
  std::atomic<bool> camera_started{false};
  bool camera_done = false;
  if (replaying) {
    replay->start(rt);
  } else {
    if (live_camera) {
      live::CameraCaptureParams cp;
      cp.left = opt.camera;
      cp.right = opt.camera_right;
      cp.side_by_side = opt.camera_side_by_side;
      cp.latency_ms = opt.camera_latency_ms;
      cp.width = rig.cam0->camera ? rig.cam0->camera->width : 0;
      cp.height = rig.cam0->camera ? rig.cam0->camera->height : 0;
      camera = std::make_unique<live::CameraCapture>(cp, [&](StereoFrame&& f) { rt.push_frame(std::move(f)); });
      if (!camera->is_file()) {
        camera_started = true;
        camera->start(live::Runtime::now_ns());
      }
    }
    live::MavlinkInputParams mp;
    mp.bind_ip = opt.mavlink_in->host;
    mp.port = opt.mavlink_in->port;
    mp.imu_message = opt.imu_message;
    mp.min_imu_rate_hz = std::min(mp.min_imu_rate_hz, 0.5 * rig.imu0.rate_hz);
    // Held while imu_in is assigned: its first sample may come before (the callback waits).
    std::unique_lock<std::mutex> constructing(t_mutex);
    imu_in = std::make_unique<live::MavlinkInputSource>(
        mp,
        [&](const ImuSample& s) {
          std::lock_guard<std::mutex> l(t_mutex);
          if (t_first < 0) t_first = s.t_ns;
          t_last = std::max(t_last, s.t_ns);
          // A video file plays as a camera triggered on the autopilot's clock, from its first IMU sample.
          if (camera && !camera_started.exchange(true)) {
            const live::MavlinkInputSource* autopilot = imu_in.get();
            camera->start(s.t_ns - autopilot->clock_offset_ns() +
                              static_cast<TimeNs>(std::llround(opt.camera_file_start_s * 1e9)),
                          [autopilot] { return autopilot->clock_offset_ns(); });
          }
          rt.push_imu(s);
        },
        [&](const live::PressureSample& p) { rt.push_pressure(p); });  // recorded by the runtime
    constructing.unlock();
    if (uses_sonar) {
      live::SonarUdpParams sp;
      const bool multicast = (live::parse_ipv4(opt.sonar_in->host) >> 28) == 14;
      sp.multicast_group = multicast ? opt.sonar_in->host : "";
      sp.bind_ip = multicast ? "0.0.0.0" : opt.sonar_in->host;
      sp.port = opt.sonar_in->port;
      sp.sonar_ip = opt.sonar_ip;
      sonar_in = std::make_unique<live::SonarUdpSource>(sp, [&](SonarScan&& s) { rt.push_scan(std::move(s)); });
    }
    if (opt.dvl_in)
      dvl_in = std::make_unique<live::DvlA50Source>(*opt.dvl_in, [&](const DvlSample& d) { rt.push_dvl(d); });
  }
  // Progress from the main thread while the sources run.
  const double span_s = opt.max_seconds > 0 ? opt.max_seconds : 0.0;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto c = rt.counts();
    const double wall_s = 1e-9 * static_cast<double>(live::Runtime::now_ns() - wall0);
    double t = 0.0;
    if (replaying && replay->t0_ns() >= 0 && replay->t_end_ns() >= 0)
      t = ns_to_sec(replay->t_end_ns() - replay->t0_ns());
    if (!replaying) t = wall_s;
    if (progress)
      progress(
          span_s > 0 ? std::min(1.0, t / span_s) : 0.0,
          strprintf(
              "%.1f s, %llu poses out, %llu frames / %llu scans dropped", t,
              static_cast<unsigned long long>(c.imu_poses),
              static_cast<unsigned long long>(c.frames_dropped_lag + c.frames_dropped_queue + c.frames_dropped_late),
              static_cast<unsigned long long>(c.scans_dropped_lag + c.scans_dropped_queue + c.scans_dropped_late)));
    if (camera && !camera_done && camera->ended()) {
      camera_done = true;
      rt.source_done(Sensor::Stereo);
    }
    if (rt.stalled()) break;
    if (replaying && replay->finished()) break;
    if (!replaying && ((span_s > 0 && wall_s >= span_s) || (opt.stop_requested && opt.stop_requested()))) break;
    if (!replaying && imu_in->status().size() > 0 && wall_s > 1.0) break;  // the IMU was refused
  }
  if (replay) replay->join();
  if (imu_in) {
    imu_in->stop();
    const live::MavlinkInputCounts c = imu_in->counts();
    if (!imu_in->status().empty()) r.warnings.push_back("mavlink-in: " + imu_in->status());
    r.warnings.push_back(
        strprintf("mavlink-in: %llu datagrams, %llu frames, %llu IMU (%.1f Hz), %llu pressure, "
                  "%llu out of order, %llu clock jumps",
                  static_cast<unsigned long long>(c.datagrams), static_cast<unsigned long long>(c.frames),
                  static_cast<unsigned long long>(c.imu), c.imu_rate_hz, static_cast<unsigned long long>(c.pressure),
                  static_cast<unsigned long long>(c.imu_out_of_order), static_cast<unsigned long long>(c.clock_jumps)));
  }
  if (dvl_in) {
    dvl_in->stop();
    const live::DvlA50Counts c = dvl_in->counts();
    if (!dvl_in->status().empty()) r.warnings.push_back("dvl-in: " + dvl_in->status());
    r.warnings.push_back(
        strprintf("dvl-in: %llu connections, %llu lines, %llu pings (%llu without bottom lock), "
                  "%llu other reports, %llu bad lines, %llu clock jumps",
                  static_cast<unsigned long long>(c.connects), static_cast<unsigned long long>(c.lines),
                  static_cast<unsigned long long>(c.pings), static_cast<unsigned long long>(c.pings_invalid),
                  static_cast<unsigned long long>(c.other), static_cast<unsigned long long>(c.bad),
                  static_cast<unsigned long long>(c.clock_jumps)));
  }
  if (camera) {
    camera->stop();
    const live::CameraCaptureCounts c = camera->counts();
    if (!camera->status().empty()) r.warnings.push_back("camera: " + camera->status());
    r.warnings.push_back(strprintf("camera: %llu frames, %llu failed reads", static_cast<unsigned long long>(c.frames),
                                   static_cast<unsigned long long>(c.read_failures)));
  }
  if (sonar_in) {
    sonar_in->stop();
    const live::SonarUdpCounts c = sonar_in->counts();
    r.warnings.push_back(
        strprintf("sonar-in: %llu datagrams, %llu scans, %llu bad, %llu duplicates, %llu reordered, "
                  "%llu lost, %llu restarts, %llu clock jumps, %llu from another address",
                  static_cast<unsigned long long>(c.datagrams), static_cast<unsigned long long>(c.scans),
                  static_cast<unsigned long long>(c.bad_packets), static_cast<unsigned long long>(c.duplicates),
                  static_cast<unsigned long long>(c.reordered), static_cast<unsigned long long>(c.lost),
                  static_cast<unsigned long long>(c.restarts), static_cast<unsigned long long>(c.clock_jumps),
                  static_cast<unsigned long long>(c.wrong_source)));
  }
  rt.finish();
  if (recorder) {
    recorder->finish();
    r.recorded = recorder->counts();
    if (!recorder->error().empty()) r.warnings.push_back("record: " + recorder->error());
  }
  if (reader_events > 20) r.warnings.push_back(strprintf("replay: %d more data events", reader_events - 20));
  if (runtime_events > 20) r.warnings.push_back(strprintf("runtime: %d more events", runtime_events - 20));
  r.wall_s = 1e-9 * static_cast<double>(live::Runtime::now_ns() - wall0);
  r.counts = rt.counts();
  r.stalled = rt.stalled();
  if (replaying)
    r.sequence_s =
        replay->t0_ns() >= 0 && replay->t_end_ns() >= 0 ? ns_to_sec(replay->t_end_ns() - replay->t0_ns()) : 0;
  else
    r.sequence_s = t_first >= 0 ? ns_to_sec(t_last - t_first) : 0.0;
  r.init_status = sys.initialized() ? "initialised: " + sys.init_status() : "never initialised: " + sys.init_status();
  r.estimator_ms = rt.estimator_ms();
  r.map_ms = rt.map_ms();
  if (feed) {
    r.odometry_sent = feed->odometry_sent();
    r.heartbeats_sent = feed->heartbeats_sent();
    r.send_errors = feed->send_errors();
    if (last_sent_ns > first_sent_ns && r.odometry_sent > 1)
      r.odometry_rate_hz =
          static_cast<double>(r.odometry_sent - 1) / (1e-9 * static_cast<double>(last_sent_ns - first_sent_ns));
  }
  traj_file.close();
  imu_file.close();
  r.outputs = {"trajectory.txt", "trajectory_imu.txt", "live_report.json"};
  write_report(opt, r, (out / "live_report.json").string());
  return r;
}

}  // namespace viso
