// The DVL updater (filter/dvl_updater.h): its Jacobians against numerical differentiation, and the
// filter on a simulated IMU and DVL (beams ray-cast in the tank) with a misaligned, mis-scaled
// instrument, a beam that sees a fish, and a lost bottom lock.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "viso/filter/dvl_initializer.h"
#include "viso/filter/dvl_updater.h"
#include "viso/filter/error_state.h"
#include "viso/filter/filter.h"
#include "viso/sim/dvl_sim.h"
#include "viso/sim/imu_sim.h"
#include "viso/sim/rig.h"
#include "viso/sim/trajectory.h"
#include "viso/sim/world.h"

using namespace viso;
using namespace viso::filter;

TEST_CASE("DVL beams: the directions of docs/data_formats.md, by hand", "[filter][dvl]") {
  // 22.5 deg from +z at azimuths 45, 135, 225, 315 deg from +x towards +y.
  const double s = std::sin(22.5 * M_PI / 180.0) / std::sqrt(2.0), c = std::cos(22.5 * M_PI / 180.0);
  const Vec3 expected[4] = {Vec3(s, s, c), Vec3(-s, s, c), Vec3(-s, -s, c), Vec3(s, -s, c)};
  for (int i = 0; i < 4; ++i) CHECK((dvl_beam_direction_D(i, 22.5) - expected[i]).norm() < 1e-12);
  CHECK(s == Approx(0.27060).epsilon(1e-4));
}

TEST_CASE("DVL beam model: the Jacobians match numerical differentiation", "[filter][dvl]") {
  ImuState x;
  x.R_WI = so3_exp(Vec3(0.3, -0.25, 1.1));
  x.p_IinW = Vec3(0.4, -1.2, 1.7);
  x.v_IinW = Vec3(0.32, -0.11, 0.07);
  x.b_g = Vec3(0.01, -0.02, 0.015);
  const Vec3 w_m(0.12, -0.3, 0.45);  // the gyro's reading; the model takes w = w_m - b_g
  const Pose T_ID(so3_exp(Vec3(M_PI, 0.02, -0.03)), Vec3(0.05, 0.02, -0.16));
  const double k = 0.004;
  for (int beam = 0; beam < 4; ++beam) {
    const Vec3 d = dvl_beam_direction_D(beam, 22.5);
    CHECK(d.norm() == Approx(1.0));
    DvlUpdater::BeamJacobians J;
    const double v0 = DvlUpdater::predicted_beam(x, w_m - x.b_g, T_ID, k, d, &J);
    const Vec3 u = x.R_WI.transpose() * x.v_IinW + (w_m - x.b_g).cross(T_ID.p);
    CHECK(v0 == Approx((1 + k) * d.dot(T_ID.R.transpose() * u)));
    const double h = 1e-6;
    for (int c = 0; c < 22; ++c) {
      ImuState y = x;
      Pose T = T_ID;
      double ky = k;
      if (c < 3)
        y.R_WI = rotation_boxplus(x.R_WI, Vec3::Unit(c) * h);
      else if (c < 6)
        y.p_IinW(c - 3) += h;
      else if (c < 9)
        y.v_IinW(c - 6) += h;
      else if (c < 12)
        y.b_g(c - 9) += h;
      else if (c < 15)
        y.b_a(c - 12) += h;
      else if (c < 18)
        T.R = rotation_boxplus(T_ID.R, Vec3::Unit(c - 15) * h);
      else if (c < 21)
        T.p(c - 18) += h;
      else
        ky += h;
      const double numeric = (DvlUpdater::predicted_beam(y, w_m - y.b_g, T, ky, d) - v0) / h;
      const double analytic = c < 15 ? J.imu(0, c) : c < 21 ? J.extrinsic(0, c - 15) : J.scale;
      INFO("beam " << beam << ", column " << c);
      CHECK(analytic == Approx(numeric).margin(1e-6));
    }
  }
}

namespace {

struct DvlRun {
  std::vector<double> vel_err_nsigma;  // velocity error over its sigma, per axis and update
  double pos_err_end_m = 0.0, path_m = 0.0;
  double scale = 0.0, scale_sigma = 0.0;
  double rot_err_deg = 0.0, rot_err_prior_deg = 0.0;
  double rot_nees = 0.0;  // of the extrinsic's rotation
  long long updates = 0, beams_gated = 0;
  std::vector<Event> events;
};

// IMU and DVL on the tank's loop; the filter initialises from the still start, then takes every
// ping. The instrument is misaligned (1.5 deg in yaw, 0.5 in pitch) and scales every beam by
// 1.004; sensor.yaml knows neither. fish_beam >= 0 adds 0.4 m/s to that beam from 15 to 18 s;
// lost_from_s > 0 makes the pings invalid for 3 s from then. velocity_only drops the beams, as a
// ROS twist does: v_D alone, its sigma the largest axis sigma of the beams' least squares (what
// import-bag takes from a twist's covariance).
DvlRun run_dvl(std::uint64_t seed, int fish_beam = -1, double lost_from_s = -1, bool velocity_only = false) {
  sim::SimConfig c;
  c.duration_s = 40.0;
  c.dvl.enabled = true;
  c.dvl.misalignment_deg = {0.0, 0.5, 1.5};
  c.dvl.scale_error = 0.004;
  const sim::Trajectory traj(c.trajectory, c.duration_s);
  const sim::World world = sim::build_world(c.world);
  const sim::ImuSequence imu = sim::simulate_imu(traj, c.imu, c.duration_s, c.start_time_ns, seed);
  std::vector<DvlSample> pings = sim::simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, seed + 1);
  for (DvlSample& p : pings) {
    const double t = 1e-9 * static_cast<double>(p.t_ns - c.start_time_ns);
    if (fish_beam >= 0 && t > 15.0 && t < 18.0 && p.beams[fish_beam].valid) p.beams[fish_beam].velocity_mps += 0.4;
    if (lost_from_s > 0 && t > lost_from_s && t < lost_from_s + 3.0) {
      p.valid = false;
      for (DvlBeam& b : p.beams) b = DvlBeam{};
    }
    if (velocity_only && p.valid) {
      Mat3 AtA = Mat3::Zero();
      for (int i = 0; i < 4; ++i)
        if (p.beams[static_cast<size_t>(i)].valid) {
          const Vec3 d = dvl_beam_direction_D(i, c.dvl.beam_angle_deg);
          AtA += d * d.transpose();
        }
      p.fom_mps = c.dvl.beam_sigma_m_s * std::sqrt(AtA.inverse().diagonal().maxCoeff());
      p.has_beams = false;
      for (DvlBeam& b : p.beams) b = DvlBeam{};
    }
  }
  const SensorInfo dvl0 = sim::dvl_sensor_info(c.dvl);
  Filter f(FilterParams{}, sim::make_rig(c).imu_noise);
  DvlUpdater dvl(DvlParams{}, dvl0, Pose());
  DvlRun out;
  size_t j = 0;
  bool attached = false;
  Vec3 p_true0, p_est0;
  Mat3 R0;  // the estimate's world to the truth's (the start's yaw is the filter's)
  for (size_t i = 0; i < imu.samples.size(); ++i) {
    f.feed_imu(imu.samples[i]);
    if (f.initialized() && !attached) {
      dvl.attach(f);
      attached = true;
      p_true0 = imu.truth[i].T_WI.p;
      p_est0 = f.state().imu().value.p_IinW;
      R0 = imu.truth[i].T_WI.R * f.state().imu().value.R_WI.transpose();
    }
    const TimeNs t_next = i + 1 < imu.samples.size() ? imu.samples[i + 1].t_ns : imu.samples[i].t_ns;
    for (; j < pings.size() && pings[j].t_ns < t_next; ++j) {
      const UpdateResult r = dvl.process(f, pings[j]);
      for (const Event& e : dvl.take_events()) out.events.push_back(e);
      if (!r.applied) continue;
      const sim::TrajectoryState st = traj.state(1e-9 * static_cast<double>(pings[j].t_ns - c.start_time_ns));
      const Vec3 v_err = R0 * f.state().imu().value.v_IinW - st.v_IinW;
      const auto P = f.state().marginal_covariance({&f.state().imu()});
      for (int a = 0; a < 3; ++a)
        out.vel_err_nsigma.push_back(std::abs(v_err(a)) / std::sqrt(P(ImuBlock::kV + a, ImuBlock::kV + a)));
    }
  }
  const double t_end = 1e-9 * static_cast<double>(f.state().imu().t_ns - c.start_time_ns);
  const Vec3 p_true = traj.state(t_end).T_WI.p - p_true0;
  const Vec3 p_est = R0 * (f.state().imu().value.p_IinW - p_est0);
  out.pos_err_end_m = (p_est - p_true).norm();
  for (double t = 0.1; t <= t_end; t += 0.1) out.path_m += (traj.state(t).T_WI.p - traj.state(t - 0.1).T_WI.p).norm();
  out.scale = dvl.scale();
  const StateBlock* sb = f.state().find("dvl_scale");
  out.scale_sigma = std::sqrt(f.state().marginal_covariance({sb})(0, 0));
  const Mat3 R_ID_true = sim::dvl_T_BD(c.dvl, true).R;
  out.rot_err_deg = so3_log(dvl.T_ID().R * R_ID_true.transpose()).norm() * 180.0 / M_PI;
  const Vec3 dtheta = rotation_boxminus(R_ID_true, dvl.T_ID().R);  // R_true = Exp(dtheta) R_est
  const Eigen::MatrixXd Pe = f.state().marginal_covariance({f.state().find("dvl_extrinsic")});
  out.rot_nees = dtheta.dot(Pe.topLeftCorner<3, 3>().ldlt().solve(dtheta));
  out.rot_err_prior_deg = so3_log(dvl0.T_BS.R * R_ID_true.transpose()).norm() * 180.0 / M_PI;
  out.updates = dvl.stats().updates;
  out.beams_gated = dvl.beams_gated();
  return out;
}

double share_within(const std::vector<double>& nsigma, double n) {
  const auto k = std::count_if(nsigma.begin(), nsigma.end(), [n](double e) { return e < n; });
  return static_cast<double>(k) / static_cast<double>(nsigma.size());
}

}  // namespace

TEST_CASE("DVL updates hold the velocity within its sigma and calibrate the instrument online", "[filter][dvl]") {
  const DvlRun r = run_dvl(31);
  // 40 s less the 1 s still window, at 12-14 Hz in the tank's 1-2 m of altitude.
  REQUIRE(r.updates > 400);
  const double share = share_within(r.vel_err_nsigma, 3.0);
  INFO("velocity within 3 sigma: " << share << "; position error at the end " << r.pos_err_end_m << " m over "
                                   << r.path_m << " m; scale " << r.scale << " +- " << r.scale_sigma
                                   << " (true 0.004); rotation error " << r.rot_err_deg << " deg (prior "
                                   << r.rot_err_prior_deg << "), NEES " << r.rot_nees);
  CHECK(share > 0.97);
  // Without a position reference the scale error and the misalignment are barely observable (the
  // accelerometer's integral is all that tells them): the estimates must stay consistent with
  // their covariance (with the camera they converge: tests/tools/test_pipeline.cpp).
  CHECK(std::abs(r.scale - 0.004) < 3.0 * r.scale_sigma);
  CHECK(r.rot_nees < 16.27);  // chi-square, 3 dof, 0.999
  // Dead reckoning on velocity: the position drifts with the yaw and the scale, not with the
  // accelerometer.
  CHECK(r.pos_err_end_m < 0.01 * r.path_m);
  CHECK(r.beams_gated < r.updates / 20);
}

TEST_CASE("DVL velocity-only pings (a ROS twist) hold the velocity within its sigma, as the beams do",
          "[filter][dvl]") {
  const DvlRun v = run_dvl(34, -1, -1, true);
  const DvlRun b = run_dvl(34);  // the same pings with their beams
  REQUIRE(v.updates > 400);
  const double share_v = share_within(v.vel_err_nsigma, 3.0), share_b = share_within(b.vel_err_nsigma, 3.0);
  INFO("velocity within 3 sigma: " << share_v << " (beams " << share_b << "); position error at the end "
                                   << v.pos_err_end_m << " m (beams " << b.pos_err_end_m << ") over " << v.path_m
                                   << " m; rotation NEES " << v.rot_nees);
  CHECK(share_v > 0.95);
  CHECK(v.rot_nees < 16.27);
  // The drift is the heading's and the misalignment's, the same with or without the beams.
  CHECK(v.pos_err_end_m < 1.2 * b.pos_err_end_m + 0.01);
}

TEST_CASE("DVL: a beam that sees a fish is refused and reported, the estimate unharmed", "[filter][dvl]") {
  const DvlRun clean = run_dvl(32);
  const DvlRun fish = run_dvl(32, 2);
  const auto n = std::count_if(fish.events.begin(), fish.events.end(),
                               [](const Event& e) { return e.kind == EventKind::DvlBeamGated && e.values[0] == 2; });
  INFO("gated beams " << fish.beams_gated << " (clean " << clean.beams_gated << "); end error " << fish.pos_err_end_m
                      << " m (clean " << clean.pos_err_end_m << ")");
  CHECK(n == 1);
  CHECK(fish.beams_gated > clean.beams_gated + 30);  // 3 s at 13 Hz
  CHECK(std::abs(fish.pos_err_end_m - clean.pos_err_end_m) < 0.02);
}

TEST_CASE("DVL: a lost bottom lock is reported and regained", "[filter][dvl]") {
  const DvlRun r = run_dvl(33, -1, 20.0);
  std::vector<EventKind> kinds;
  for (const Event& e : r.events) kinds.push_back(e.kind);
  REQUIRE(kinds.size() == 2);
  CHECK(kinds[0] == EventKind::DvlLost);
  CHECK(kinds[1] == EventKind::DvlRegained);
  CHECK(r.events[1].values[0] == Approx(3.0).margin(0.2));
  CHECK(ns_to_sec(r.events[0].t_ns) - ns_to_sec(r.events[1].t_ns) < 0);
}

TEST_CASE("DVL start: moving from the first sample, the tilt and velocity from the DVL and the IMU",
          "[filter][dvl][init]") {
  sim::SimConfig c;
  c.duration_s = 6.0;
  c.trajectory.still_s = 0.0;
  c.trajectory.ramp_s = 2.0;
  const sim::Trajectory traj(c.trajectory, c.duration_s);
  const sim::World world = sim::build_world(c.world);
  for (std::uint64_t seed : {41, 42, 43}) {
    const sim::ImuSequence imu = sim::simulate_imu(traj, c.imu, c.duration_s, c.start_time_ns, seed);
    const std::vector<DvlSample> pings = sim::simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, seed + 1);
    const SensorInfo dvl0 = sim::dvl_sensor_info(c.dvl);
    DvlInitializer init(DvlInitParams{}, InitParams{}, dvl0, Pose(), 9.81);
    ImuBuffer buffer(10.0);
    InitResult r;
    MotionNote first_note;
    size_t j = 0;
    for (const ImuSample& s : imu.samples) {
      buffer.push(s);
      for (; j < pings.size() && pings[j].t_ns <= s.t_ns; ++j) {
        init.add(pings[j]);
        if (first_note.t_to_ns < first_note.t_from_ns) first_note = init.motion_over(1.0);
        if (!r.ok) r = init.try_initialize(buffer, 0);
      }
      if (r.ok) break;
    }
    INFO("seed " << seed << ": " << r.reason);
    REQUIRE(r.ok);
    // The first ping already moves (the ramp starts at once): the veto a still window gets.
    CHECK(first_note.t_to_ns >= first_note.t_from_ns);
    CHECK(first_note.reason.find("the DVL measured") != std::string::npos);
    const double t = 1e-9 * static_cast<double>(r.t_ns - c.start_time_ns);
    CHECK(t < 1.3);  // a window of 1 s of pings
    const sim::TrajectoryState st = traj.state(t);
    // Tilt: the angle between the estimated and the true gravity directions in the body.
    const Vec3 up_est = r.x.R_WI.transpose() * Vec3::UnitZ(), up_true = st.T_WI.R.transpose() * Vec3::UnitZ();
    const double tilt_err = std::acos(std::min(1.0, up_est.dot(up_true)));
    const double v_err = std::abs((r.x.R_WI.transpose() * r.x.v_IinW).norm() - st.v_IinW.norm());
    const double body_v_err = (r.x.R_WI.transpose() * r.x.v_IinW - st.T_WI.R.transpose() * st.v_IinW).norm();
    INFO("tilt error " << tilt_err << " rad (sigma " << std::sqrt(r.P(0, 0)) << "), body velocity error " << body_v_err
                       << " m/s of " << st.v_IinW.norm());
    CHECK(tilt_err < 3.0 * std::sqrt(r.P(0, 0)));
    CHECK(body_v_err < 3.0 * std::sqrt(r.P(ImuBlock::kV, ImuBlock::kV)));
    CHECK(v_err < 0.05);
  }
}
