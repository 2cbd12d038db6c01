#pragma once
// `viso live`: the System under the real-time runtime (viso/live/runtime.h), fed by a paced
// replay of a sequence folder, the IMU-rate pose to the autopilot as MAVLink ODOMETRY.
#include <functional>
#include <optional>
#include <string>

#include "viso/core/timing.h"
#include "viso/estimator/system_config.h"
#include "viso/live/dvl_a50.h"
#include "viso/live/runtime.h"
#include "viso/live/udp.h"
#include "viso/tools/bag_import.h"

namespace viso {

struct LiveOptions {
  // Sources: a sequence folder replayed, or live sensors (then `rig` names the folder whose
  // mav0/<sensor>/sensor.yaml files describe them).
  std::string replay;
  std::optional<live::UdpEndpoint> mavlink_in;  // the autopilot's IMU (and pressure) over MAVLink
  std::optional<live::UdpEndpoint> sonar_in;    // the Sonar 3D-15; host "224.0.0.96" joins the group
  std::string sonar_ip;                         // accept sonar datagrams only from this address
  std::optional<live::DvlA50Params> dvl_in;     // the DVL A50's TCP JSON API (run.use_dvl)
  std::string imu_message = "HIGHRES_IMU";
  // The camera (live/camera_capture.h): a device, pipeline or video file; a second device for
  // cam1, or one side-by-side source; its latency; when a video file starts after the first IMU
  // sample's arrival.
  std::string camera, camera_right;
  bool camera_side_by_side = false;
  double camera_latency_ms = 0.0, camera_file_start_s = 0.0;
  std::string rig;
  BagImportOptions bag_topics;  // a ROS bag replayed: its topics (empty: found by type)
  std::string record_dir;       // non-empty: everything received is written there as a sequence folder
  std::string out_dir = "out/live";
  double speed = 1.0;
  double max_seconds = 0.0;  // sensor time of a replay; wall time of a live run (0: until stopped)
  std::optional<live::UdpEndpoint> mavlink_out;
  SystemConfig config;
  // Polled by a live run: true ends it (the command line sets it on SIGINT).
  std::function<bool()> stop_requested;
};

struct LiveResult {
  std::string mode;
  double sequence_s = 0, wall_s = 0;
  live::RuntimeCounts counts;
  bool stalled = false;
  std::string init_status;
  // From an IMU sample's arrival: to the pose callback, and to its ODOMETRY datagram leaving.
  TimingStats latency_callback_ms, latency_datagram_ms;
  uint64_t odometry_sent = 0, heartbeats_sent = 0, send_errors = 0;
  double odometry_rate_hz = 0;     // sent / wall span of the stream
  TimingStats odometry_period_ms;  // between successive datagrams
  TimingStats estimator_ms, map_ms;
  long long poses = 0;  // update-rate poses
  live::RecorderCounts recorded;
  std::vector<std::string> outputs;
  std::vector<std::string> warnings;  // the live sources' refusals and counts
};

LiveResult run_live(const LiveOptions& opt, const std::function<void(double, const std::string&)>& progress);

}  // namespace viso
