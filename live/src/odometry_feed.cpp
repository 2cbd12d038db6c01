#include "viso/live/odometry_feed.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace viso::live {
namespace {
constexpr double kDeg = M_PI / 180.0;
using Mat6 = Eigen::Matrix<double, 6, 6>;

Vec3 vec3(const std::vector<double>& v, const char* name) {
  if (v.size() != 3) throw std::invalid_argument(std::string("mavlink.") + name + ": needs 3 numbers");
  return Vec3(v[0], v[1], v[2]);
}

// Upper triangle of a 6x6 matrix, row-major, as ODOMETRY's 21 floats.
std::array<float, 21> upper_triangle(const Mat6& C) {
  std::array<float, 21> out{};
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) out[static_cast<size_t>(k++)] = static_cast<float>(C(i, j));
  return out;
}
}  // namespace

Mat3 rotation_from_rpy_deg(const Vec3& rpy_deg) {
  return (Eigen::AngleAxisd(rpy_deg.z() * kDeg, Vec3::UnitZ()) * Eigen::AngleAxisd(rpy_deg.y() * kDeg, Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy_deg.x() * kDeg, Vec3::UnitX()))
      .toRotationMatrix();
}

OdometryConverter::OdometryConverter(const OdometryParams& params) : p_(params) {
  if (!(p_.rate_hz >= 4.0 && p_.rate_hz <= 50.0))
    throw std::invalid_argument("mavlink.rate_hz: " + std::to_string(p_.rate_hz) + " outside 4-50 Hz");
  R_VI_ = rotation_from_rpy_deg(vec3(p_.R_VI_rpy_deg, "R_VI_rpy_deg"));
  p_VinI_ = -R_VI_.transpose() * vec3(p_.p_IinV_m, "p_IinV_m");
}

void OdometryConverter::set_origin(const filter::PoseOutput& pose) {
  const Mat3 R_WV = pose.T_WI.R * R_VI_.transpose();
  const Vec3 p_VinW = pose.T_WI * p_VinI_;
  Vec3 x = R_WV.col(0);
  x.z() = 0.0;
  if (x.norm() < 1e-6) x = R_WV.col(2).cross(Vec3::UnitZ());  // pointing straight up or down
  x.normalize();
  const Vec3 z(0.0, 0.0, -1.0);
  Mat3 R_WL;
  R_WL.col(0) = x, R_WL.col(1) = z.cross(x), R_WL.col(2) = z;
  T_WL_ = Pose(R_WL, p_VinW);
  origin_set_ = true;
}

Pose OdometryConverter::T_LV(const filter::PoseOutput& pose) const {
  const Pose T_WV(pose.T_WI.R * R_VI_.transpose(), pose.T_WI * p_VinI_);
  return T_WL_.inverse() * T_WV;
}

mavlink::Odometry OdometryConverter::convert(const filter::PoseOutput& pose, uint8_t reset_counter,
                                             int8_t quality) const {
  mavlink::Odometry o;
  o.time_usec = static_cast<uint64_t>(std::max<TimeNs>(0, pose.t_ns) / 1000);
  const Pose T = T_LV(pose);
  o.x = static_cast<float>(T.p.x()), o.y = static_cast<float>(T.p.y()), o.z = static_cast<float>(T.p.z());
  const Quat q(T.R);
  o.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  // Velocity and rates in V: v_V = R_VI (R_WI^T v_IinW + w_I x p_VinI), w_V = R_VI w_I.
  const Mat3& R_WI = pose.T_WI.R;
  const Vec3 v_I = R_WI.transpose() * pose.v_IinW;
  const Vec3 v_V = R_VI_ * (v_I + pose.w_I.cross(p_VinI_));
  const Vec3 w_V = R_VI_ * pose.w_I;
  o.vx = static_cast<float>(v_V.x()), o.vy = static_cast<float>(v_V.y()), o.vz = static_cast<float>(v_V.z());
  o.rollspeed = static_cast<float>(w_V.x()), o.pitchspeed = static_cast<float>(w_V.y());
  o.yawspeed = static_cast<float>(w_V.z());
  // Covariances. The filter's errors: R_true = Exp(theta_W) R, p_true = p + dp, v_true = v + dv.
  // p_V = p_I + R_WI p_VinI moves by dp - [R_WI p_VinI]x theta; in L: R_LW times that; the
  // attitude error in L: R_LW theta.
  const Mat3 R_LW = T_WL_.R.transpose();
  const Eigen::Matrix<double, 9, 9>& P = pose.cov;  // [theta_W, p, v]
  Eigen::Matrix<double, 6, 9> J = Eigen::Matrix<double, 6, 9>::Zero();
  J.block<3, 3>(0, 0) = -R_LW * skew(R_WI * p_VinI_);
  J.block<3, 3>(0, 3) = R_LW;
  J.block<3, 3>(3, 0) = R_LW;
  o.pose_covariance = upper_triangle(J * P * J.transpose());
  // v_V = R_VI R_WI^T v_IinW (+ the lever arm's rate term, whose error is the gyro's): with
  // R_WI perturbed, d(R^T v) = R^T [v]x theta.
  Eigen::Matrix<double, 6, 9> Jv = Eigen::Matrix<double, 6, 9>::Zero();
  Jv.block<3, 3>(0, 0) = R_VI_ * R_WI.transpose() * skew(pose.v_IinW);
  Jv.block<3, 3>(0, 6) = R_VI_ * R_WI.transpose();
  Mat6 Cv = Jv * P * Jv.transpose();
  Cv.bottomRightCorner<3, 3>() = Mat3::Identity() * p_.gyro_rate_variance;
  o.velocity_covariance = upper_triangle(Cv);
  o.frame_id = mavlink::kMavFrameLocalFrd;
  o.child_frame_id = mavlink::kMavFrameBodyFrd;
  o.reset_counter = reset_counter;
  o.estimator_type = mavlink::kEstimatorTypeVio;
  o.quality = quality;
  return o;
}

void FeedQuality::on_event(const Event& e) {
  switch (e.kind) {
    case EventKind::VisionLost: vision_lost_ = true; break;
    case EventKind::VisionRegained: vision_lost_ = false; break;
    case EventKind::SonarLost: sonar_lost_ = true; break;
    case EventKind::SonarRegained: sonar_lost_ = sonar_weak_ = false; break;
    case EventKind::SonarWeakGeometry: sonar_weak_ = true; break;
    case EventKind::Diverged: diverged_ = true; break;
    case EventKind::DvlLost: dvl_lost_ = true; break;
    case EventKind::DvlRegained: dvl_lost_ = false; break;
    case EventKind::SensorSilent:
    case EventKind::SensorResumed: {
      const bool silent = e.kind == EventKind::SensorSilent;
      if (e.sensor == Sensor::Stereo) camera_silent_ = silent;
      if (e.sensor == Sensor::Sonar) sonar_silent_ = silent;
      break;
    }
    default: break;
  }
}

int8_t FeedQuality::quality() const {
  if (diverged_) return -1;
  int q = 100;
  if (camera_ && (vision_lost_ || camera_silent_)) q -= 50;
  if (sonar_ && (sonar_lost_ || sonar_silent_)) q -= 30;
  if (sonar_ && sonar_weak_) q -= 20;
  if (dvl_lost_) q -= 40;  // only a run with the DVL reports it
  return static_cast<int8_t>(std::max(0, q));
}

bool RateLimiter::due(int64_t now_ns) {
  if (next_ns_ < 0 || now_ns - next_ns_ >= period_ns_) next_ns_ = now_ns;  // first, or fell behind
  if (now_ns < next_ns_) return false;
  next_ns_ += period_ns_;
  return true;
}

}  // namespace viso::live

namespace viso::live {

MavlinkOdometryOutput::MavlinkOdometryOutput(const OdometryParams& params, const UdpEndpoint& to, bool uses_camera,
                                             bool uses_sonar)
    : params_(params), sender_(to), converter_(params), quality_(uses_camera, uses_sonar), limiter_(params.rate_hz) {
  if (params_.system_id < 1 || params_.system_id > 255 || params_.component_id < 1 || params_.component_id > 255)
    throw std::invalid_argument("mavlink.system_id and component_id must be 1-255");
  heartbeat_ = std::thread([this] { heartbeat_loop(); });
}

MavlinkOdometryOutput::~MavlinkOdometryOutput() {
  {
    std::lock_guard<std::mutex> l(stop_mutex_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  heartbeat_.join();
}

template <class M>
void MavlinkOdometryOutput::send_message(const M& m) {
  std::lock_guard<std::mutex> l(mutex_);
  sender_.send(
      mavlink::encode(m, seq_++, static_cast<uint8_t>(params_.system_id), static_cast<uint8_t>(params_.component_id)));
}

void MavlinkOdometryOutput::heartbeat_loop() {
  mavlink::Heartbeat h;
  h.type = mavlink::kMavTypeOnboardController;
  h.autopilot = mavlink::kMavAutopilotInvalid;
  h.system_status = mavlink::kMavStateActive;
  std::unique_lock<std::mutex> l(stop_mutex_);
  while (!stop_) {
    l.unlock();
    send_message(h);
    ++heartbeats_sent_;
    l.lock();
    stop_cv_.wait_for(l, std::chrono::seconds(1), [this] { return stop_; });
  }
}

bool MavlinkOdometryOutput::on_pose(const filter::PoseOutput& pose, int64_t now_ns) {
  mavlink::Odometry o;
  {
    std::lock_guard<std::mutex> l(mutex_);
    if (new_origin_) {
      converter_.set_origin(pose);
      new_origin_ = false;
    }
    if (!limiter_.due(now_ns)) return false;
    o = converter_.convert(pose, reset_counter_, quality_.quality());
  }
  send_message(o);
  ++odometry_sent_;
  return true;
}

void MavlinkOdometryOutput::on_event(const Event& e) {
  std::lock_guard<std::mutex> l(mutex_);
  quality_.on_event(e);
}

void MavlinkOdometryOutput::on_reset() {
  std::lock_guard<std::mutex> l(mutex_);
  new_origin_ = true;
  ++reset_counter_;
  quality_.on_reset();
}

}  // namespace viso::live
