// The depth updater (filter/depth_updater.h): its Jacobian against numerical differentiation,
// and the filter on a simulated IMU and pressure sensor, pitching, with and without the lever arm.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "viso/filter/depth_updater.h"
#include "viso/filter/dvl_updater.h"
#include "viso/filter/error_state.h"
#include "viso/filter/filter.h"
#include "viso/sim/dvl_sim.h"
#include "viso/sim/imu_sim.h"
#include "viso/sim/pressure_sim.h"
#include "viso/sim/rig.h"
#include "viso/sim/trajectory.h"
#include "viso/sim/world.h"

using namespace viso;
using namespace viso::filter;

TEST_CASE("depth model: the Jacobian matches numerical differentiation", "[filter][depth]") {
  ImuState x;
  x.R_WI = so3_exp(Vec3(0.3, -0.25, 1.1));
  x.p_IinW = Vec3(0.4, -1.2, 1.7);
  x.v_IinW = Vec3(0.2, 0.1, -0.05);
  const Vec3 p_SinI(-0.12, 0.10, 0.06);
  const double z_s = 2.85;
  Eigen::Matrix<double, 1, 15> H;
  const double d0 = DepthUpdater::predicted_depth(x, p_SinI, z_s, &H);
  CHECK(d0 == Approx(z_s - (x.p_IinW + x.R_WI * p_SinI).z()));
  const double h = 1e-6;
  for (int k = 0; k < 15; ++k) {
    Eigen::Matrix<double, 15, 1> e = Eigen::Matrix<double, 15, 1>::Zero();
    e(k) = h;
    ImuState y = x;  // y = x ⊞ e (error_state.h)
    y.R_WI = rotation_boxplus(x.R_WI, e.segment<3>(0));
    y.p_IinW += e.segment<3>(3);
    y.v_IinW += e.segment<3>(6);
    const double numeric = (DepthUpdater::predicted_depth(y, p_SinI, z_s) - d0) / h;
    INFO("column " << k);
    CHECK(H(0, k) == Approx(numeric).margin(1e-6));
  }
  // Yaw (rotation about the world's z) moves no depth: the updater leaves yaw unobserved.
  CHECK(H(0, 2) == Approx(0.0).margin(1e-15));
}

namespace {

struct DepthRun {
  std::vector<double> err_m, sigma_m;  // height error of the IMU and its sigma, per update
  double nis_mean = 0.0;
  long long updates = 0;
};

// IMU and pressure sensor on the tank's loop, pitching by 12 deg; the filter initialises from
// the still start, then takes every depth sample. lever_known: the updater is told the sensor's
// lever arm (else the sensor is assumed at the IMU).
DepthRun run_depth(bool lever_known, std::uint64_t seed) {
  sim::SimConfig c;
  c.duration_s = 40.0;
  c.trajectory.pitch_amp_deg = 12.0;
  c.depth.enabled = true;
  const sim::Trajectory traj(c.trajectory, c.duration_s);
  const sim::ImuSequence imu = sim::simulate_imu(traj, c.imu, c.duration_s, c.start_time_ns, seed);
  const double z_surface = sim::water_surface_z_m(c.world);
  const std::vector<PressureSample> pressure =
      sim::simulate_pressure(traj, c.depth, z_surface, c.duration_s, c.start_time_ns, seed + 1);
  SensorInfo depth0 = sim::depth_sensor_info(c.depth);
  if (!lever_known) depth0.T_BS = Pose();
  const ImuNoise noise = sim::make_rig(c).imu_noise;
  Filter f(FilterParams{}, noise);
  DepthParams dp;
  DepthUpdater depth(dp, depth0, Pose());
  DepthRun out;
  size_t j = 0;
  TimeNs t_init = -1;
  double z_true0 = 0, z_est0 = 0;
  for (size_t i = 0; i < imu.samples.size(); ++i) {
    f.feed_imu(imu.samples[i]);
    if (f.initialized() && t_init < 0) {
      t_init = f.state().imu().t_ns;
      z_true0 = imu.truth[i].T_WI.p.z();
      z_est0 = f.state().imu().value.p_IinW.z();
    }
    const TimeNs t_next = i + 1 < imu.samples.size() ? imu.samples[i + 1].t_ns : imu.samples[i].t_ns;
    for (; j < pressure.size() && pressure[j].t_ns < t_next; ++j) {
      const UpdateResult r = depth.process(f, pressure[j]);
      if (!r.applied || pressure[j].t_ns - t_init < sec_to_ns(5.0)) continue;
      // The truth at the sample: the trajectory (the world's z is the truth's, shifted to the start).
      const sim::TrajectoryState st = traj.state(1e-9 * static_cast<double>(pressure[j].t_ns - c.start_time_ns));
      const double z_true = st.T_WI.p.z() - z_true0;
      const double z_est = f.state().imu().value.p_IinW.z() - z_est0;
      const auto P = f.state().marginal_covariance({&f.state().imu()});
      out.err_m.push_back(z_est - z_true);
      out.sigma_m.push_back(std::sqrt(P(ImuBlock::kP + 2, ImuBlock::kP + 2)));
    }
  }
  out.nis_mean = depth.innovation_nis_mean();
  out.updates = depth.stats().updates;
  return out;
}

}  // namespace

TEST_CASE("depth updates hold the height within their noise while pitching, the lever arm included",
          "[filter][depth]") {
  const DepthRun good = run_depth(true, 21);
  REQUIRE(good.updates > 1500);
  int within = 0;
  double worst = 0;
  for (size_t k = 0; k < good.err_m.size(); ++k) {
    within += std::abs(good.err_m[k]) < 3.0 * good.sigma_m[k];
    worst = std::max(worst, std::abs(good.err_m[k]));
  }
  const double share = static_cast<double>(within) / static_cast<double>(good.err_m.size());
  // sigma of one sample: 20 Pa / (997 * 9.81) = 2.0 mm; the filter's height sigma is below it.
  INFO("within 3 sigma: " << share << ", worst " << worst << " m, last sigma " << good.sigma_m.back() << " m, NIS mean "
                          << good.nis_mean);
  CHECK(share > 0.97);
  CHECK(good.sigma_m.back() < 0.002);
  CHECK(worst < 0.01);
  CHECK(good.nis_mean > 0.6);
  CHECK(good.nis_mean < 1.5);
  // The sensor 12 cm behind the IMU, pitching by 12 deg, moves 2.5 cm up and down that the IMU
  // does not. The IMU cannot tell (a 2.5 cm swing over a 70 s lap is micro-g): without the lever
  // arm the filter puts the sensor's swing on the IMU, beyond its own noise.
  const DepthRun no_lever = run_depth(false, 21);
  int no_lever_within = 0;
  double no_lever_worst = 0;
  for (size_t k = 0; k < no_lever.err_m.size(); ++k) {
    no_lever_within += std::abs(no_lever.err_m[k]) < 3.0 * no_lever.sigma_m[k];
    no_lever_worst = std::max(no_lever_worst, std::abs(no_lever.err_m[k]));
  }
  const double no_lever_share = static_cast<double>(no_lever_within) / static_cast<double>(no_lever.err_m.size());
  INFO("without the lever arm: within 3 sigma " << no_lever_share << ", worst " << no_lever_worst << " m");
  CHECK(no_lever_share < 0.5);
  CHECK(no_lever_worst > 3.0 * worst);
}

namespace {

struct ScaleCheck {
  double scale = 0.0, sigma = 0.0;
  double depth_innovation_mean = 0.0, depth_nis = 0.0;
  long long depth_innovations = 0;
  int reported = 0;
};

// IMU, depth and DVL, 90 s, heaving by 0.6 m and pitching by 12 deg; sensor.yaml says
// told_density, the water is true_density. The samples are taken in time order.
ScaleCheck run_scale_check(double told_density, double true_density, std::uint64_t seed) {
  sim::SimConfig c;
  c.duration_s = 90.0;
  c.trajectory.depth_amp_m = 0.6;
  c.trajectory.pitch_amp_deg = 12.0;
  c.depth.enabled = true;
  c.depth.fluid_density_kg_m3 = told_density;
  c.depth.true_fluid_density_kg_m3 = true_density;
  c.dvl.enabled = true;
  const sim::Trajectory traj(c.trajectory, c.duration_s);
  const sim::World world = sim::build_world(c.world);
  const sim::ImuSequence imu = sim::simulate_imu(traj, c.imu, c.duration_s, c.start_time_ns, seed);
  const std::vector<PressureSample> pressure =
      sim::simulate_pressure(traj, c.depth, sim::water_surface_z_m(c.world), c.duration_s, c.start_time_ns, seed + 1);
  const std::vector<DvlSample> pings = sim::simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, seed + 2);
  Filter f(FilterParams{}, sim::make_rig(c).imu_noise);
  DepthUpdater depth(DepthParams{}, sim::depth_sensor_info(c.depth), Pose());
  DvlParams dp;
  dp.check_depth_scale = true;
  DvlUpdater dvl(dp, sim::dvl_sensor_info(c.dvl), Pose());
  ScaleCheck out;
  size_t j = 0, k = 0;
  bool attached = false;
  for (size_t i = 0; i < imu.samples.size(); ++i) {
    f.feed_imu(imu.samples[i]);
    if (f.initialized() && !attached) dvl.attach(f), attached = true;
    const TimeNs t_next = i + 1 < imu.samples.size() ? imu.samples[i + 1].t_ns : imu.samples[i].t_ns;
    while ((j < pressure.size() && pressure[j].t_ns < t_next) || (k < pings.size() && pings[k].t_ns < t_next)) {
      const bool ping = k < pings.size() && pings[k].t_ns < t_next &&
                        (j >= pressure.size() || pressure[j].t_ns >= t_next || pings[k].t_ns < pressure[j].t_ns);
      if (ping) {
        dvl.process(f, pings[k++]);
        for (const Event& e : dvl.take_events()) out.reported += e.kind == EventKind::DepthScaleSuspect;
      } else {
        depth.process(f, pressure[j++]);
      }
    }
  }
  out.scale = dvl.vertical_scale();
  out.sigma = dvl.vertical_scale_sigma();
  out.depth_innovation_mean = depth.innovation_mean();
  out.depth_nis = depth.innovation_nis_mean();
  out.depth_innovations = depth.innovations();
  return out;
}

}  // namespace

TEST_CASE("a wrong fluid density (sea water told, fresh true) is found against the DVL, the right one is not",
          "[filter][depth][dvl]") {
  // 1025 told, 997 true: every depth change 2.73 % short.
  for (std::uint64_t seed : {41, 42, 43}) {
    const ScaleCheck right = run_scale_check(997.0, 997.0, seed);
    const ScaleCheck wrong = run_scale_check(1025.0, 997.0, seed);
    INFO("seed " << seed << ": right " << 100 * right.scale << " +- " << 100 * right.sigma << " %, wrong "
                 << 100 * wrong.scale << " +- " << 100 * wrong.sigma << " %; the depth's own innovations: mean "
                 << right.depth_innovation_mean << " / " << wrong.depth_innovation_mean << " of "
                 << right.depth_innovations << ", NIS " << right.depth_nis << " / " << wrong.depth_nis);
    CHECK(right.reported == 0);
    CHECK(std::abs(right.scale) < 3.0 * right.sigma + 0.002);
    CHECK(wrong.reported == 1);
    // About half of the 2.73 %: the filter's vertical velocity is halfway between the depth's and
    // the DVL's (the true DVL's own scale error, +0.2 %, is in it too).
    CHECK(wrong.scale < -0.008);
    CHECK(wrong.scale > -0.03);
  }
}
