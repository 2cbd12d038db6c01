// Trajectory derivatives against numerical differentiation; IMU model against integration.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "../common/process_temp_dir.h"

#include "viso/io/config.h"

#include "viso/sim/imu_sim.h"
#include "viso/sim/presets.h"
#include "viso/sim/trajectory.h"

using namespace viso;
using namespace viso::sim;

TEST_CASE("trajectory derivatives match numerical differentiation", "[sim][trajectory]") {
  for (const char* pattern : {"loop", "figure8", "lawnmower", "wall_survey"}) {
    TrajectoryParams p;
    p.pattern = pattern;
    const Trajectory tr(p, 60.0);
    const double h = 1e-4;
    for (double t : {1.0, 3.7, 4.9, 7.5, 13.2, 29.0, 44.4}) {
      const TrajectoryState a = tr.state(t - h), s = tr.state(t), b = tr.state(t + h);
      const Vec3 v_num = (b.T_WI.p - a.T_WI.p) / (2 * h);
      const Vec3 acc_num = (b.v_IinW - a.v_IinW) / (2 * h);
      const Vec3 w_num = so3_log(a.T_WI.R.transpose() * b.T_WI.R) / (2 * h);
      INFO(pattern << " t=" << t);
      CHECK((v_num - s.v_IinW).norm() < 1e-6);
      CHECK((acc_num - s.a_IinW).norm() < 1e-5);
      CHECK((w_num - s.omega_I).norm() < 1e-6);
    }
  }
}

TEST_CASE("the vehicle stands still, then moves at ROV speeds with small roll and pitch", "[sim][trajectory]") {
  for (const char* preset : {"tank_normal", "lake"}) {
    const SimConfig c = make_preset(preset);
    const Trajectory tr(c.trajectory, c.duration_s);
    for (double t = 0; t <= c.trajectory.still_s; t += 0.25) {
      const TrajectoryState s = tr.state(t);
      CHECK(s.v_IinW.norm() == 0.0);
      CHECK(s.omega_I.norm() == 0.0);
      CHECK(s.a_IinW.norm() == 0.0);
    }
    double vmin = 1e9, vmax = 0, tilt_max = 0;
    for (double t = c.trajectory.still_s + c.trajectory.ramp_s; t <= c.duration_s; t += 0.1) {
      const TrajectoryState s = tr.state(t);
      vmin = std::min(vmin, s.v_IinW.norm()), vmax = std::max(vmax, s.v_IinW.norm());
      const Vec3 z_body = s.T_WI.R.col(2);
      tilt_max = std::max(tilt_max, std::acos(std::clamp(z_body.z(), -1.0, 1.0)) * 180 / M_PI);
    }
    INFO(preset << ": speed " << vmin << " .. " << vmax << " m/s, tilt up to " << tilt_max << " deg");
    CHECK(vmin >= 0.1);
    CHECK(vmax <= 0.5);
    CHECK(tilt_max < 6.0);
  }
}

TEST_CASE("integrating the noise-free IMU reproduces the ground-truth position within 1 cm after 30 s", "[sim][imu]") {
  SimConfig c = make_preset("tank_normal");
  c.imu.noise_free = true;  // biases stay at their (non-zero) initial values
  const Trajectory tr(c.trajectory, 30.0);
  const ImuSequence seq = simulate_imu(tr, c.imu, 30.0, 0, 1);
  REQUIRE(seq.samples.size() == 6001);
  const Vec3 bg = seq.truth[0].bias_gyro_radps, ba = seq.truth[0].bias_accel_mps2;
  CHECK(bg.norm() > 1e-3);
  CHECK(ba.norm() > 1e-2);
  // Start from the true state at t = 0 s; per step: rotation by the mean rate, Simpson's rule on
  // the world acceleration a_W = R a_m + g at the step's start, middle and end.
  Mat3 R = seq.truth[0].T_WI.R;
  Vec3 p = seq.truth[0].T_WI.p, v = seq.truth[0].v_IinW_mps;
  for (size_t k = 0; k + 1 < seq.samples.size(); ++k) {
    const double dt = ns_to_sec(seq.samples[k + 1].t_ns - seq.samples[k].t_ns);
    const Vec3 w0 = seq.samples[k].gyro_radps - bg, w1 = seq.samples[k + 1].gyro_radps - bg;
    const Vec3 f0 = seq.samples[k].accel_mps2 - ba, f1 = seq.samples[k + 1].accel_mps2 - ba;
    const Vec3 w_mid = 0.5 * (w0 + w1);
    const Mat3 R_mid = R * so3_exp(w_mid * dt / 2), R1 = R * so3_exp(w_mid * dt);
    const Vec3 a0 = R * f0 + kGravityW, am = R_mid * (0.5 * (f0 + f1)) + kGravityW, a1 = R1 * f1 + kGravityW;
    p += v * dt + dt * dt / 6.0 * (a0 + 2.0 * am);
    v += dt / 6.0 * (a0 + 4.0 * am + a1);
    R = R1;
  }
  const double err = (p - seq.truth.back().T_WI.p).norm();
  INFO("position error after 30 s: " << err << " m");
  CHECK(err < 0.01);
  CHECK(rotation_angle_between(R, seq.truth.back().T_WI.R) < 1e-4);
}

TEST_CASE("IMU white noise and bias random walk follow the noise densities", "[sim][imu]") {
  SimConfig c = make_preset("tank_normal");
  c.trajectory.still_s = 100;  // at rest: the measurement is bias + noise + gravity reaction
  const Trajectory tr(c.trajectory, 60.0);
  const ImuSequence seq = simulate_imu(tr, c.imu, 60.0, 0, 3);
  const double sg = c.imu.gyro_noise_density * std::sqrt(c.imu.rate_hz);
  double s2 = 0;
  size_t n = 0;
  for (size_t k = 0; k < seq.samples.size(); ++k) {
    const Vec3 e = seq.samples[k].gyro_radps - seq.truth[k].bias_gyro_radps;  // truth omega = 0
    s2 += e.squaredNorm(), n += 3;
  }
  const double sigma = std::sqrt(s2 / n);
  INFO("gyro noise sigma " << sigma << ", expected " << sg);
  CHECK(std::abs(sigma - sg) < 0.03 * sg);
  // Bias increments: sigma = random_walk * sqrt(dt).
  double b2 = 0;
  for (size_t k = 1; k < seq.truth.size(); ++k)
    b2 += (seq.truth[k].bias_accel_mps2 - seq.truth[k - 1].bias_accel_mps2).squaredNorm();
  const double sb = std::sqrt(b2 / (3.0 * (seq.truth.size() - 1)));
  const double sb_expected = c.imu.accel_random_walk * std::sqrt(1.0 / c.imu.rate_hz);
  CHECK(std::abs(sb - sb_expected) < 0.03 * sb_expected);
  // At rest with z up, the accelerometer reads +9.81 along body z (specific force).
  const Vec3 f = seq.samples[100].accel_mps2 - seq.truth[100].bias_accel_mps2;
  const Vec3 f_expected = seq.truth[100].T_WI.R.transpose() * Vec3(0, 0, 9.81);
  CHECK((f - f_expected).norm() < 6 * c.imu.accel_noise_density * std::sqrt(c.imu.rate_hz));
}

TEST_CASE("a TUM trajectory is splined with exact derivatives and held still at the start", "[sim][trajectory]") {
  const std::string path = (viso_test::process_temp_dir() / "traj.tum").string();
  {
    std::ofstream o(path);
    o << "# t x y z qx qy qz qw\n";
    for (int k = 0; k <= 60; ++k) {
      const double t = 100.0 + k, a = 0.05 * k;
      const Quat q(Eigen::AngleAxisd(a + M_PI / 2, Vec3::UnitZ()));
      o << t << " " << 3 * std::cos(a) << " " << 3 * std::sin(a) << " " << 1.2 << " " << q.x() << " " << q.y() << " "
        << q.z() << " " << q.w() << "\n";
    }
  }
  TrajectoryParams p;
  p.pattern = "tum";
  p.tum_file = path;
  const Trajectory tr(p, 50.0);
  CHECK(tr.state(1.0).v_IinW.norm() == 0.0);
  CHECK((tr.state(0.0).T_WI.p - Vec3(3, 0, 1.2)).norm() < 1e-9);
  const double h = 1e-4;
  for (double t : {4.2, 10.0, 30.5}) {
    const TrajectoryState a = tr.state(t - h), s = tr.state(t), b = tr.state(t + h);
    CHECK(((b.T_WI.p - a.T_WI.p) / (2 * h) - s.v_IinW).norm() < 1e-6);
    CHECK(((b.v_IinW - a.v_IinW) / (2 * h) - s.a_IinW).norm() < 1e-5);
    CHECK((so3_log(a.T_WI.R.transpose() * b.T_WI.R) / (2 * h) - s.omega_I).norm() < 1e-6);
  }
  // Well after the ramp the spline time runs at 1: the pose is the file's (s = t - still - ramp / 2).
  const double s_file = 30.0 - p.still_s - 0.5 * p.ramp_s;
  CHECK((tr.state(30.0).T_WI.p - Vec3(3 * std::cos(0.05 * s_file), 3 * std::sin(0.05 * s_file), 1.2)).norm() < 1e-3);
  std::remove(path.c_str());
  p.tum_file = "/nonexistent.tum";
  CHECK_THROWS(Trajectory(p, 10.0));
}

TEST_CASE("the simulator configuration round-trips through YAML and rejects unknown keys", "[sim][config]") {
  SimConfig c = make_preset("tank_blackout");
  c.camera.baseline_m = 0.2;
  const std::string path = (viso_test::process_temp_dir() / "sim_cfg.yaml").string();
  { std::ofstream(path) << config::dump_yaml(c); }
  SimConfig d;  // defaults, then the file
  config::load_yaml_file(path, d);
  CHECK(config::dump_yaml(d) == config::dump_yaml(c));
  { std::ofstream(path) << "camera:\n  baseline: 0.1\n"; }
  CHECK_THROWS_AS(config::load_yaml_file(path, d), InputError);
  std::remove(path.c_str());
  CHECK_THROWS_AS(make_preset("tank_foggy"), std::invalid_argument);
}

TEST_CASE("the example override files in config/sim load onto a preset", "[sim][config]") {
  for (const char* f : {"tank_figure8.yaml", "tank_wall_survey.yaml"}) {
    SimConfig c = make_preset("tank_normal");
    config::load_yaml_file(std::string(VISO_SOURCE_DIR) + "/config/sim/" + f, c);
    const Trajectory tr(c.trajectory, c.duration_s);
    CHECK(tr.state(30.0).v_IinW.norm() > 0.05);
  }
}

TEST_CASE("the streaming IMU simulator gives simulate_imu's samples and truth", "[sim][imu]") {
  // Same draws in the same order: equal to rounding (the two loops fuse multiply-adds differently).
  SimConfig c = make_preset("tank_normal");
  const Trajectory tr(c.trajectory, 20.0);
  const ImuSequence seq = simulate_imu(tr, c.imu, 20.0, 1000, 7);
  ImuSimulator stream(tr, c.imu, 1000, 7);
  double worst_gyro = 0.0, worst_accel = 0.0, worst_bias = 0.0;
  bool same_times = true;
  for (size_t k = 0; k < seq.samples.size(); ++k) {
    ImuSample m;
    GroundTruthState g;
    stream.next(&m, &g);
    same_times = same_times && m.t_ns == seq.samples[k].t_ns && g.t_ns == seq.truth[k].t_ns;
    worst_gyro = std::max(worst_gyro, (m.gyro_radps - seq.samples[k].gyro_radps).cwiseAbs().maxCoeff());
    worst_accel = std::max(worst_accel, (m.accel_mps2 - seq.samples[k].accel_mps2).cwiseAbs().maxCoeff());
    worst_bias = std::max(worst_bias, (g.bias_accel_mps2 - seq.truth[k].bias_accel_mps2).cwiseAbs().maxCoeff());
  }
  CHECK(same_times);
  CHECK(worst_gyro < 1e-14);
  CHECK(worst_accel < 1e-13);
  CHECK(worst_bias < 1e-14);
}

TEST_CASE("IMU mount vibration: its tones in the measurements, not in the truth", "[sim][imu]") {
  SimConfig c = make_preset("tank_normal");
  c.trajectory.still_s = 100;
  const Trajectory tr(c.trajectory, 10.0);
  const ImuSequence quiet = simulate_imu(tr, c.imu, 10.0, 0, 5);
  c.imu.vibration_accel_mps2 = {0.4, 1.5, 0.22};
  c.imu.vibration_gyro_radps = {0.11, 0.02, 0.027};
  c.imu.vibration_hz = 18.0;
  const ImuSequence vib = simulate_imu(tr, c.imu, 10.0, 0, 5);
  REQUIRE(vib.samples.size() == quiet.samples.size());
  // The same draws of noise and bias: the difference is the tone alone, of std amplitude / sqrt 2
  // per axis (10 s hold whole cycles of 16.56, 18 and 19.44 Hz to within 1 %), zero mean.
  Vec3 s_a = Vec3::Zero(), s2_a = Vec3::Zero(), s2_g = Vec3::Zero();
  for (size_t k = 0; k < vib.samples.size(); ++k) {
    const Vec3 da = vib.samples[k].accel_mps2 - quiet.samples[k].accel_mps2;
    const Vec3 dg = vib.samples[k].gyro_radps - quiet.samples[k].gyro_radps;
    s_a += da, s2_a += da.cwiseProduct(da), s2_g += dg.cwiseProduct(dg);
    CHECK(vib.truth[k].T_WI.p == quiet.truth[k].T_WI.p);
    CHECK(vib.truth[k].v_IinW_mps == quiet.truth[k].v_IinW_mps);
  }
  const double n = static_cast<double>(vib.samples.size());
  for (int k = 0; k < 3; ++k) {
    CHECK(std::sqrt(s2_a[k] / n) == Approx(c.imu.vibration_accel_mps2[k] / std::sqrt(2.0)).epsilon(0.02));
    CHECK(std::sqrt(s2_g[k] / n) == Approx(c.imu.vibration_gyro_radps[k] / std::sqrt(2.0)).epsilon(0.02));
    CHECK(std::abs(s_a[k] / n) < 0.01 * c.imu.vibration_accel_mps2[k]);
  }
  // The streaming simulator makes the same tones.
  ImuSimulator stream(tr, c.imu, 0, 5);
  for (size_t k = 0; k < 500; ++k) {
    ImuSample m;
    stream.next(&m);
    CHECK((m.accel_mps2 - vib.samples[k].accel_mps2).norm() < 1e-12);
    CHECK((m.gyro_radps - vib.samples[k].gyro_radps).norm() < 1e-12);
  }
  // Bad configurations are named.
  c.imu.vibration_hz = 0.0;
  CHECK_THROWS_WITH(simulate_imu(tr, c.imu, 1.0, 0, 5), Catch::Contains("imu.vibration_hz"));
  c.imu.vibration_hz = 18.0;
  c.imu.vibration_accel_mps2 = {0.4};
  CHECK_THROWS_WITH(simulate_imu(tr, c.imu, 1.0, 0, 5), Catch::Contains("imu.vibration_accel_mps2"));
}
