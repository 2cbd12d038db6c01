#include "viso/sim/dvl_sim.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "viso/sim/rig.h"

namespace viso::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;

Vec3 vec3(const std::vector<double>& v) { return Vec3(v.at(0), v.at(1), v.at(2)); }

}  // namespace

Pose dvl_T_BD(const DvlSensorSimParams& p, bool true_pose) {
  // Facing down, x forward: D's y = body -y, z = body -z.
  Mat3 R_BDnom = Mat3::Identity();
  R_BDnom(1, 1) = -1.0, R_BDnom(2, 2) = -1.0;
  const Vec3 m = vec3(p.mount_rpy_deg) * kDeg;
  Mat3 R = R_BDnom * rot_rpy(m.x(), m.y(), m.z());
  if (true_pose) {
    const Vec3 e = vec3(p.misalignment_deg) * kDeg;
    R = R * rot_rpy(e.x(), e.y(), e.z());
  }
  return Pose(R, vec3(p.position_m));
}

std::vector<DvlSample> simulate_dvl(const Trajectory& traj, const World& world, const DvlSensorSimParams& p,
                                    double duration_s, TimeNs start_ns, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Pose T_BD = dvl_T_BD(p, true);
  const double cos_cut = std::cos(p.grazing_cutoff_deg * kDeg);
  std::vector<DvlSample> out;
  double altitude = 1.0;  // the last ping's, for the next interval
  for (double t = p.start_offset_s; t <= duration_s;) {
    const TrajectoryState st = traj.state(t);
    const Pose T_WD = st.T_WI * T_BD;
    // The instrument's velocity over the bottom, in D: v_I + w x p_DinI, turned into D.
    const Vec3 v_D = T_BD.R.transpose() * (st.T_WI.R.transpose() * st.v_IinW + st.omega_I.cross(T_BD.p));
    DvlSample d;
    d.t_ns = start_ns + static_cast<TimeNs>(std::llround(t * 1e9));
    d.has_beams = true;
    Eigen::Matrix<double, 4, 3> A;
    Eigen::Vector4d b;
    int n = 0;
    double alt_sum = 0.0;
    for (int i = 0; i < 4; ++i) {
      DvlBeam& beam = d.beams[static_cast<std::size_t>(i)];
      const Vec3 dir_D = dvl_beam_direction_D(i, p.beam_angle_deg);
      const Vec3 dir_W = T_WD.R * dir_D;
      SurfaceHit hit;
      const bool drop = U(rng) < p.dropout;
      const double noise = p.beam_sigma_m_s * N(rng);
      if (drop || !world.ray_cast(T_WD.p, dir_W, p.range_max_m, &hit)) continue;
      if (hit.t < p.range_min_m || -hit.n_W.dot(dir_W) < cos_cut) continue;
      beam.valid = true;
      beam.distance_m = hit.t;
      beam.velocity_mps = (1.0 + p.scale_error) * dir_D.dot(v_D) + noise;
      A.row(n) = dir_D.transpose();
      b(n) = beam.velocity_mps;
      alt_sum += hit.t * dir_D.z();
      ++n;
    }
    if (n >= 3) {
      // v_D by least squares over the valid beams; fom: the sigma of its components.
      const Eigen::MatrixXd An = A.topRows(n), AtA = An.transpose() * An;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(AtA);
      d.v_D_mps = ldlt.solve(An.transpose() * b.head(n));
      const Eigen::MatrixXd C = ldlt.solve(Eigen::MatrixXd::Identity(3, 3));
      d.fom_mps = p.beam_sigma_m_s * std::sqrt(C.trace() / 3.0);
      d.altitude_m = alt_sum / n;
      d.valid = true;
      altitude = d.altitude_m;
    }
    out.push_back(d);
    const double interval = std::min(1.0 / p.rate_hz + altitude * p.interval_per_altitude_s_m, 1.0 / p.rate_min_hz);
    t += interval;
  }
  return out;
}

SensorInfo dvl_sensor_info(const DvlSensorSimParams& p) {
  SensorInfo s;
  s.name = "dvl0";
  s.sensor_type = "dvl";
  s.comment = "VISO-F simulator DVL (facing down)";
  s.rate_hz = p.rate_hz;
  s.T_BS = dvl_T_BD(p, false);
  DvlSensorParams q;
  q.beam_angle_deg = p.beam_angle_deg;
  q.beam_sigma_m_s = p.beam_sigma_m_s;
  q.scale_error = p.scale_error;
  q.range_min_m = p.range_min_m;
  q.range_max_m = p.range_max_m;
  s.dvl = q;
  return s;
}

}  // namespace viso::sim
