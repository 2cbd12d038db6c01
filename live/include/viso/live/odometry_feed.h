#pragma once
// The controller's pose feed: the IMU-rate pose as MAVLink ODOMETRY for ArduSub's EKF3
// (docs/ardusub.md). Frames:
//   W  the estimator's world: z up, gravity -z, heading wherever the start left it;
//   I  the IMU body the filter estimates (x forward, y left, z up for the project's rigs);
//   V  the vehicle's forward-right-down body, V <- I a configured rotation and lever arm
//      (default: the IMU at the vehicle's origin, axes FLU -> FRD, i.e. roll 180 deg);
//   L  local forward-right-down, fixed when the first pose arrives: origin at the vehicle, x its
//      heading projected on the horizontal, z down (-z_W), y = z x x. A re-initialisation fixes
//      a new one and raises reset_counter.
// Sent: position p_VinL, attitude q_LV (w, x, y, z), velocity and rates in V (child frame
// BODY_FRD), covariances from the filter's [theta_W, p, v] one mapped to L (pose: x y z and the
// attitude error as a rotation vector in L; velocity: in V; rates: the gyro's white noise).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "viso/core/events.h"
#include "viso/core/geometry.h"
#include "viso/estimator/live_params.h"
#include "viso/filter/filter.h"
#include "viso/live/mavlink_messages.h"
#include "viso/live/udp.h"

namespace viso::live {

// Rotation R_VI from roll, pitch, yaw in degrees (R = Rz(yaw) Ry(pitch) Rx(roll)).
Mat3 rotation_from_rpy_deg(const Vec3& rpy_deg);

// The pose conversion alone (no clock, no socket).
class OdometryConverter {
 public:
  explicit OdometryConverter(const OdometryParams& params);
  bool has_origin() const { return origin_set_; }
  // Fixes L at this pose (see above).
  void set_origin(const filter::PoseOutput& pose);
  const Pose& T_WL() const { return T_WL_; }
  // The vehicle's pose in L and the message (the origin must be set).
  Pose T_LV(const filter::PoseOutput& pose) const;
  mavlink::Odometry convert(const filter::PoseOutput& pose, uint8_t reset_counter, int8_t quality) const;

 private:
  OdometryParams p_;
  Mat3 R_VI_;
  Vec3 p_VinI_;  // the vehicle origin in the IMU frame
  Pose T_WL_;
  bool origin_set_ = false;
};

// The quality field from the health events: 100 while every sensor in use tracks; vision lost
// or the camera silent -50, sonar lost or silent -30, sonar weak geometry -20 (until regained or the next good window),
// the DVL's bottom lock lost -40;
// 0 at the least while estimating; -1 after divergence (until a re-initialisation).
class FeedQuality {
 public:
  FeedQuality(bool uses_camera, bool uses_sonar) : camera_(uses_camera), sonar_(uses_sonar) {}
  void on_event(const Event& e);
  void on_reset() { diverged_ = false, vision_lost_ = false, sonar_lost_ = false, sonar_weak_ = false; }
  int8_t quality() const;

 private:
  bool camera_, sonar_;
  bool vision_lost_ = false, sonar_lost_ = false, sonar_weak_ = false, diverged_ = false;
  bool camera_silent_ = false, sonar_silent_ = false;  // the source delivers nothing (a reset does not end that)
  bool dvl_lost_ = false;                              // until DvlRegained (a reset does not end that)
};

// Wall-clock rate limiter of the stream: due(now) is true at most once per period; a late call
// keeps the schedule (the next one is a period after the due time, not after now) unless it
// fell more than a period behind.
class RateLimiter {
 public:
  explicit RateLimiter(double rate_hz) : period_ns_(static_cast<int64_t>(1e9 / rate_hz)) {}
  bool due(int64_t now_ns);

 private:
  int64_t period_ns_;
  int64_t next_ns_ = -1;
};

// The feed over UDP: ODOMETRY at the set rate from the IMU-rate poses (wall-clock schedule),
// HEARTBEAT at 1 Hz from its own thread (component 197, MAV_TYPE_ONBOARD_CONTROLLER,
// MAV_AUTOPILOT_INVALID, the vehicle's system id), one sequence number for both. Thread-safe:
// poses, events and resets may come from different threads.
class MavlinkOdometryOutput {
 public:
  MavlinkOdometryOutput(const OdometryParams& params, const UdpEndpoint& to, bool uses_camera, bool uses_sonar);
  ~MavlinkOdometryOutput();
  MavlinkOdometryOutput(const MavlinkOdometryOutput&) = delete;
  MavlinkOdometryOutput& operator=(const MavlinkOdometryOutput&) = delete;

  // Every IMU-rate pose with the wall time now [ns, steady clock]; true when an ODOMETRY left.
  bool on_pose(const filter::PoseOutput& pose, int64_t now_ns);
  void on_event(const Event& e);
  // A re-initialisation or a jump: the next pose fixes a new local frame, reset_counter + 1.
  void on_reset();

  uint64_t odometry_sent() const { return odometry_sent_; }
  uint64_t heartbeats_sent() const { return heartbeats_sent_; }
  uint64_t send_errors() const { return sender_.errors(); }
  uint8_t reset_counter() const { return reset_counter_; }
  const OdometryConverter& converter() const { return converter_; }

 private:
  template <class M>
  void send_message(const M& m);
  void heartbeat_loop();

  OdometryParams params_;
  UdpSender sender_;
  std::mutex mutex_;  // the sender's sequence, the converter's origin, the quality
  OdometryConverter converter_;
  FeedQuality quality_;
  RateLimiter limiter_;
  uint8_t seq_ = 0;
  std::atomic<uint8_t> reset_counter_{0};
  bool new_origin_ = true;
  std::atomic<uint64_t> odometry_sent_{0}, heartbeats_sent_{0};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread heartbeat_;
};

}  // namespace viso::live
