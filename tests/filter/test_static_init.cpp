// Static initialiser on a still and a moving synthetic IMU stream; a still sequence yields poses
// that stay put (<= 1 cm over 5 s) through the IMU-rate pose feed.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "viso/filter/filter.h"

using namespace viso;
using namespace viso::filter;

namespace {

// A still IMU with tilt R_WI_true, biases and noise per the densities (200 Hz).
std::vector<ImuSample> still_imu(double seconds, const Mat3& R_WI, const Vec3& bg, const Vec3& ba, const ImuNoise& n,
                                 unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0, 1);
  const double dt = 0.005;
  std::vector<ImuSample> v;
  for (int k = 0; k * dt <= seconds; ++k) {
    ImuSample s;
    s.t_ns = sec_to_ns(100.0 + k * dt);
    s.gyro_radps = bg + Vec3(N(rng), N(rng), N(rng)) * n.gyroscope_noise_density / std::sqrt(dt);
    s.accel_mps2 = R_WI.transpose() * Vec3(0, 0, 9.81) + ba +
                   Vec3(N(rng), N(rng), N(rng)) * n.accelerometer_noise_density / std::sqrt(dt);
    v.push_back(s);
  }
  return v;
}

// Feeds the stream; when the filter started, and the last reason it gave for not starting.
struct InitTrace {
  TimeNs t_init_ns = 0;
  std::string last_refusal;
};
InitTrace feed_all(Filter& f, const std::vector<ImuSample>& imu) {
  InitTrace tr;
  for (const ImuSample& s : imu) {
    f.feed_imu(s);
    if (!f.initialized()) tr.last_refusal = f.init_status();
    if (f.initialized() && tr.t_init_ns == 0) tr.t_init_ns = s.t_ns;
  }
  return tr;
}

}  // namespace

TEST_CASE("static initialiser aligns gravity and the gyro bias while still", "[filter][init]") {
  const ImuNoise noise;  // EuRoC-like densities
  const Mat3 R_true = so3_exp(Vec3(0.08, -0.05, 0.7));
  const Vec3 bg(0.003, -0.002, 0.001), ba(0.0, 0.0, 0.0);
  FilterParams fp;
  Filter f(fp, noise);
  std::vector<PoseOutput> poses;
  f.set_pose_callback([&](const PoseOutput& o) { poses.push_back(o); });
  const auto imu = still_imu(7.0, R_true, bg, ba, noise, 1);
  TimeNs t_init = 0;
  for (const ImuSample& s : imu) {
    f.feed_imu(s);
    if (f.initialized() && t_init == 0) t_init = s.t_ns;
  }
  REQUIRE(f.initialized());
  // Initialised during the still period, as soon as a full window was seen.
  CHECK(ns_to_sec(t_init - imu.front().t_ns) == Approx(fp.init.window_s).margin(0.02));
  // Gravity: roll and pitch from the accel direction (yaw is arbitrary).
  const Vec3 z_est = f.state().imu().value.R_WI.transpose() * Vec3::UnitZ();
  const Vec3 z_true = R_true.transpose() * Vec3::UnitZ();
  CHECK(std::acos(std::min(1.0, z_est.dot(z_true))) < 1e-3);
  CHECK((f.state().imu().value.b_g - bg).norm() < 5e-4);
  // Poses stay put: drift over the 5 s after initialisation.
  REQUIRE(!poses.empty());
  const Vec3 p0 = poses.front().T_WI.p;
  double drift = 0.0;
  for (const PoseOutput& o : poses)
    if (o.t_ns <= poses.front().t_ns + sec_to_ns(5.0)) drift = std::max(drift, (o.T_WI.p - p0).norm());
  INFO("drift " << drift << " m, zupts " << f.zupt_count());
  CHECK(drift < 0.01);
  CHECK(f.zupt_count() > 10);
  CHECK(poses.back().cov.allFinite());
  f.state().check("after still sequence");
}

TEST_CASE("static initialiser refuses while moving, and its fallback", "[filter][init]") {
  const ImuNoise noise;
  // Sway and rotation: accel varies by ~0.5 m/s^2, gyro by ~0.2 rad/s.
  std::vector<ImuSample> imu;
  for (int k = 0; k < 1200; ++k) {
    const double t = k * 0.005;
    ImuSample s;
    s.t_ns = sec_to_ns(t);
    s.gyro_radps = Vec3(0.2 * std::sin(3 * t), 0.1 * std::cos(2 * t), 0.05);
    s.accel_mps2 = Vec3(0.5 * std::sin(2 * t), 0.3 * std::cos(3 * t), 9.81);
    imu.push_back(s);
  }
  {
    FilterParams fp;
    fp.init.fallback_after_s = 0.0;  // never
    Filter f(fp, noise);
    for (const ImuSample& s : imu) f.feed_imu(s);
    CHECK_FALSE(f.initialized());
    CHECK(f.init_status().find("moving") != std::string::npos);
  }
  {
    // The default refuses for fallback_after_s, then falls back.
    Filter f(FilterParams(), noise);
    TimeNs t_init = 0;
    for (const ImuSample& s : imu) {
      f.feed_imu(s);
      if (f.initialized() && t_init == 0) t_init = s.t_ns;
    }
    REQUIRE(f.initialized());
    CHECK(ns_to_sec(t_init) == Approx(FilterParams().init.fallback_after_s).margin(0.01));
  }
  {
    FilterParams fp;
    fp.init.fallback_after_s = 3.0;
    Filter f(fp, noise);
    TimeNs t_init = 0;
    for (const ImuSample& s : imu) {
      f.feed_imu(s);
      if (f.initialized() && t_init == 0) t_init = s.t_ns;
    }
    REQUIRE(f.initialized());
    CHECK(ns_to_sec(t_init) == Approx(3.0).margin(0.01));
    CHECK(f.init_status().find("fallback") != std::string::npos);
    // The fallback prior is wide: velocity sigma as configured.
    CHECK(std::sqrt(f.state().covariance()(6, 6)) > 0.1);
  }
}

TEST_CASE("static initialiser: the still limits follow the IMU's own noise after the low-pass", "[filter][init]") {
  // A cheap MEMS IMU, 5x EuRoC's densities: at 200 Hz its accel's white noise alone has a std of
  // 0.14 m/s^2, three times max_accel_std, but 0.026 m/s^2 after the 5 Hz low-pass: it starts
  // from stillness at the first full window, as a good IMU does.
  FilterParams fp;
  for (double scale : {5.0, 30.0}) {
    ImuNoise noisy;
    noisy.accelerometer_noise_density *= scale;
    noisy.gyroscope_noise_density *= scale;
    const Mat3 R_true = so3_exp(Vec3(-0.04, 0.06, 1.2));
    const Vec3 bg(0.002, 0.001, -0.003);
    const auto still = still_imu(3.0, R_true, bg, Vec3::Zero(), noisy, 3);
    Filter f(fp, noisy);
    const InitTrace tr = feed_all(f, still);
    INFO("noise x" << scale << ": " << tr.last_refusal << " / " << f.init_status());
    REQUIRE(f.initialized());
    CHECK(f.init_status().find("still for") == 0);
    CHECK(ns_to_sec(tr.t_init_ns - still.front().t_ns) == Approx(fp.init.window_s).margin(0.02));
    // Gravity from 200 samples of scale x 0.028 m/s^2 noise: 2e-4 rad per unit scale, 4 sigma.
    const Vec3 z_est = f.state().imu().value.R_WI.transpose() * Vec3::UnitZ();
    const Vec3 z_true = R_true.transpose() * Vec3::UnitZ();
    CHECK(std::acos(std::min(1.0, z_est.dot(z_true))) < 4.0 * scale * 0.028 / std::sqrt(200.0) / 9.81 + 1e-4);
  }
  // The limit widens only as far as the noise needs: with 30x noise (0.85 m/s^2 raw, 0.16 after
  // the low-pass, limit 0.31) a sway of 1 m/s^2 at 1 Hz (std 0.71 over any 1 s window) is
  // motion, and is refused.
  ImuNoise noisy;
  noisy.accelerometer_noise_density *= 30.0;
  noisy.gyroscope_noise_density *= 30.0;
  auto sway = still_imu(4.0, Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), noisy, 5);
  for (ImuSample& s : sway) s.accel_mps2.x() += std::sin(2.0 * M_PI * ns_to_sec(s.t_ns));
  fp.init.fallback_after_s = 0.0;
  Filter g(fp, noisy);
  const InitTrace tr = feed_all(g, sway);
  INFO(tr.last_refusal);
  CHECK_FALSE(g.initialized());
  CHECK(tr.last_refusal.find("moving: accel std") == 0);
}

TEST_CASE("static initialiser: a still start on a vibrating vehicle initialises within 1 s", "[filter][init]") {
  // Rotor vibration as on the real EuRoC recording (accel std 1.1 m/s^2, gyro 0.08 rad/s, at
  // 17-21 Hz) and a thruster's (0.4 m/s^2 at 45 Hz): zero mean, so the low-passed window is
  // still; the raw std is 20-40 times the old fixed limit.
  struct Vib {
    double accel_mps2, gyro_radps, hz;
  };
  for (const Vib& vib : {Vib{1.55, 0.11, 18.0}, Vib{0.55, 0.02, 45.0}}) {
    const ImuNoise noise;
    const Mat3 R_true = so3_exp(Vec3(0.3, -0.2, 0.4));
    const Vec3 bg(0.001, -0.004, 0.08);  // EuRoC's z gyro bias is 0.08 rad/s
    auto imu = still_imu(3.0, R_true, bg, Vec3::Zero(), noise, 11);
    for (ImuSample& s : imu) {
      const double t = ns_to_sec(s.t_ns);
      for (int k = 0; k < 3; ++k) {
        const double f_hz = vib.hz * (1.0 + 0.08 * (k - 1)), ph = 1.3 * k;
        s.accel_mps2[k] += vib.accel_mps2 * std::sin(2.0 * M_PI * f_hz * t + ph);
        s.gyro_radps[k] += vib.gyro_radps * std::sin(2.0 * M_PI * f_hz * t + 0.7 + ph);
      }
    }
    FilterParams fp;
    fp.init.fallback_after_s = 0.0;
    Filter f(fp, noise);
    const InitTrace tr = feed_all(f, imu);
    INFO(vib.hz << " Hz: " << tr.last_refusal << " / " << f.init_status());
    REQUIRE(f.initialized());
    CHECK(ns_to_sec(tr.t_init_ns - imu.front().t_ns) <= fp.init.window_s + 0.02);
    // A sinusoid of amplitude A averaged over 1 s leaves at most A / (pi f): 0.03 m/s^2 at 18 Hz.
    const Vec3 z_est = f.state().imu().value.R_WI.transpose() * Vec3::UnitZ();
    const Vec3 z_true = R_true.transpose() * Vec3::UnitZ();
    CHECK(std::acos(std::min(1.0, z_est.dot(z_true))) < vib.accel_mps2 / (M_PI * vib.hz) / 9.81 + 1e-3);
    CHECK((f.state().imu().value.b_g - bg).norm() < vib.gyro_radps / (M_PI * vib.hz) * 2.0 + 5e-4);
  }
}

TEST_CASE("lowpass_std: white noise gain, and vibration against motion", "[filter][init]") {
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0, 1);
  const int box = 20, n = 40000;  // 200 Hz, 5 Hz
  std::vector<ImuSample> v(n);
  for (int i = 0; i < n; ++i) v[i].accel_mps2 = Vec3(N(rng), N(rng), N(rng));
  std::vector<const ImuSample*> w;
  for (const auto& s : v) w.push_back(&s);
  const LowPassStats white = lowpass_std(w, box);
  // The triangle of 39 taps: sum h^2 = (2 box^2 + 1) / (3 box^3).
  CHECK(white.noise_gain == Approx(std::sqrt((2.0 * box * box + 1) / (3.0 * box * box * box))).epsilon(1e-12));
  for (int k = 0; k < 3; ++k) CHECK(white.accel[k] == Approx(white.noise_gain).epsilon(0.05));
  // A 20 Hz sinusoid keeps under 1/50 of its std, a 1 Hz one over 90 %.
  for (double hz : {20.0, 1.0}) {
    for (int i = 0; i < n; ++i) v[i].accel_mps2 = Vec3::Constant(std::sin(2.0 * M_PI * hz * i / 200.0));
    const double ratio = lowpass_std(w, box).accel.x() / std::sqrt(0.5);
    INFO(hz << " Hz: " << ratio);
    CHECK((hz > 10 ? ratio < 0.02 : ratio > 0.9));
  }
}

TEST_CASE("static initialiser: another sensor's motion note refuses the still windows it overlaps", "[filter][init]") {
  const ImuNoise noise;
  const auto still = still_imu(4.0, Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), noise, 9);
  FilterParams fp;
  fp.init.fallback_after_s = 0.0;
  Filter f(fp, noise);
  // The camera saw its features move from 100.5 s to 101.5 s (the IMU starts at 100 s).
  MotionNote note;
  note.t_from_ns = sec_to_ns(100.5);
  note.t_to_ns = sec_to_ns(101.5);
  note.reason = "the camera's features moved";
  f.note_motion(note);
  const InitTrace tr = feed_all(f, still);
  const TimeNs t_init = tr.t_init_ns;
  const std::string& refusal = tr.last_refusal;
  CHECK(refusal == "moving: the camera's features moved");
  REQUIRE(f.initialized());
  // The first 1 s window that starts after the noted motion ends at 102.5 s.
  CHECK(ns_to_sec(t_init) == Approx(102.5).margin(0.01));
}

TEST_CASE("zero-velocity updates on a vibrating IMU: with the camera's stillness, guarded by the low-pass",
          "[filter][init][zupt]") {
  const ImuNoise noise;
  auto imu = still_imu(6.0, so3_exp(Vec3(0.1, 0.2, 0.0)), Vec3(0.002, 0.0, 0.01), Vec3::Zero(), noise, 21);
  for (ImuSample& s : imu) {
    const double t = ns_to_sec(s.t_ns);
    for (int k = 0; k < 3; ++k) {
      s.accel_mps2[k] += 1.55 * std::sin(2.0 * M_PI * 18.0 * (1.0 + 0.08 * (k - 1)) * t + 1.3 * k);
      s.gyro_radps[k] += 0.05 * std::sin(2.0 * M_PI * 18.0 * (1.0 + 0.08 * (k - 1)) * t + 0.4 + 1.3 * k);
    }
  }
  // camera_still: the camera saw its features still since the start; sway: a 2 Hz motion it missed.
  auto run = [&](bool camera_still, double sway_mps2, double* drift_m) {
    Filter f(FilterParams(), noise);
    std::vector<PoseOutput> poses;
    f.set_pose_callback([&](const PoseOutput& o) { poses.push_back(o); });
    for (ImuSample s : imu) {
      s.accel_mps2.y() += sway_mps2 * std::sin(2.0 * M_PI * 2.0 * ns_to_sec(s.t_ns));
      f.feed_imu(s);
      if (camera_still && f.initialized()) f.note_still(imu.front().t_ns, s.t_ns);
    }
    REQUIRE(f.initialized());
    *drift_m = (poses.back().T_WI.p - poses.front().T_WI.p).norm();
    return std::make_pair(f.zupt_count(), f.zupt_vibration_count());
  };
  double drift = 0.0;
  // No camera: the raw test fails on the vibration, and nothing else may claim stillness.
  CHECK(run(false, 0.0, &drift).first == 0);
  // The camera's stillness: ZUPTs at their 10 Hz rate from 0.5 s after initialisation on.
  const auto with_camera = run(true, 0.0, &drift);
  CHECK(with_camera.first == with_camera.second);
  CHECK(with_camera.second >= 40);
  // The vibration's own velocity (1.55 / (2 pi 18) = 1.4 cm/s amplitude) bounds what each
  // update can pin; 5 s of them keep the IMU-only drift under a centimetre.
  INFO("drift " << drift);
  CHECK(drift < 0.01);
  // A low-frequency motion the camera missed (1 m/s^2 at 2 Hz, 8 cm/s: about 0.4 m/s^2 std after
  // the low-pass over the window's 0.3 s it leaves) is not vibration: the guard (0.2) refuses it.
  CHECK(run(true, 1.0, &drift).second == 0);
}
