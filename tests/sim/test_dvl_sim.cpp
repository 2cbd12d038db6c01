// The simulated DVL (sim/dvl_sim.h) against the trajectory's truth: each valid beam is the true
// velocity along it, scaled, within its noise; v_D is their least squares; the range and the
// grazing cutoff invalidate beams; the rate falls with altitude.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "viso/sim/dvl_sim.h"
#include "viso/sim/trajectory.h"
#include "viso/sim/world.h"

using namespace viso;
using namespace viso::sim;

TEST_CASE("simulated DVL: beams are the true velocity along them, scaled, within their noise", "[sim][dvl]") {
  SimConfig c;
  c.duration_s = 30.0;
  c.dvl.scale_error = 0.01;
  c.dvl.misalignment_deg = {1.0, -2.0, 3.0};
  const Trajectory traj(c.trajectory, c.duration_s);
  const World world = build_world(c.world);
  const std::vector<DvlSample> pings = simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, 5);
  const Pose T_BD = dvl_T_BD(c.dvl, true);
  REQUIRE(pings.size() > 300);  // 12-14 Hz over the tank floor
  double sum_sq = 0.0, sum_fom = 0.0;
  long long n = 0, valid = 0;
  for (const DvlSample& p : pings) {
    const TrajectoryState st = traj.state(1e-9 * static_cast<double>(p.t_ns - c.start_time_ns));
    const Vec3 v_D = T_BD.R.transpose() * (st.T_WI.R.transpose() * st.v_IinW + st.omega_I.cross(T_BD.p));
    if (!p.valid) continue;
    ++valid;
    for (int i = 0; i < 4; ++i) {
      const DvlBeam& b = p.beams[static_cast<std::size_t>(i)];
      if (!b.valid) continue;
      const double e = b.velocity_mps - 1.01 * dvl_beam_direction_D(i, c.dvl.beam_angle_deg).dot(v_D);
      sum_sq += e * e;
      ++n;
      // The floor is 1-2 m below: the range along a 22.5 deg beam is the altitude / cos(22.5 deg), roughly.
      CHECK(b.distance_m > 0.5);
      CHECK(b.distance_m < 3.0);
    }
    CHECK((p.v_D_mps - 1.01 * v_D).norm() < 6.0 * p.fom_mps);
    sum_fom += p.fom_mps;
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(n));
  INFO("beam residual rms " << rms << " m/s over " << n << " beams");
  CHECK(rms == Approx(c.dvl.beam_sigma_m_s).epsilon(0.1));
  CHECK(valid > 0.95 * static_cast<double>(pings.size()));
  // About 1 % of beams dropped at random.
  CHECK(static_cast<double>(n) > 0.97 * 4.0 * static_cast<double>(valid));
  CHECK(sum_fom / static_cast<double>(valid) > 0.5 * c.dvl.beam_sigma_m_s);
}

TEST_CASE("simulated DVL: out of range, or tilted to graze the floor, its beams are invalid", "[sim][dvl]") {
  SimConfig c;
  c.duration_s = 5.0;
  c.dvl.dropout = 0.0;
  const Trajectory traj(c.trajectory, c.duration_s);
  const World world = build_world(c.world);
  {
    DvlSensorSimParams p = c.dvl;
    p.range_max_m = 0.5;  // the floor is farther
    for (const DvlSample& d : simulate_dvl(traj, world, p, c.duration_s, c.start_time_ns, 6)) {
      CHECK_FALSE(d.valid);
      for (const DvlBeam& b : d.beams) CHECK_FALSE(b.valid);
    }
  }
  {
    // The beams meet the floor at about 22.5 deg (the vehicle pitches and rolls a few degrees):
    // a cutoff under that invalidates most, one well over it none.
    DvlSensorSimParams p = c.dvl;
    long long beams_lo = 0, beams_hi = 0, pings = 0;
    p.grazing_cutoff_deg = 15.0;
    for (const DvlSample& d : simulate_dvl(traj, world, p, c.duration_s, c.start_time_ns, 6)) {
      ++pings;
      for (const DvlBeam& b : d.beams) beams_lo += b.valid;
    }
    p.grazing_cutoff_deg = 35.0;
    for (const DvlSample& d : simulate_dvl(traj, world, p, c.duration_s, c.start_time_ns, 6))
      for (const DvlBeam& b : d.beams) beams_hi += b.valid;
    CHECK(beams_lo < pings / 2);
    CHECK(beams_hi > 0.97 * 4.0 * static_cast<double>(pings));  // a few meet the pipe or a box steeply
  }
  {
    // Higher up, fewer pings: 1 / (1 / 15 Hz + altitude 0.004 s/m) against the floor's 1-2 m.
    DvlSensorSimParams p = c.dvl;
    p.interval_per_altitude_s_m = 0.1;
    const auto slow = simulate_dvl(traj, world, p, c.duration_s, c.start_time_ns, 6);
    const auto fast = simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, 6);
    CHECK(slow.size() < fast.size() * 0.6);
    CHECK(slow.size() >= static_cast<std::size_t>(c.duration_s * p.rate_min_hz) - 1);
  }
}
