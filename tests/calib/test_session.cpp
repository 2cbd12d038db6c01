// The whole start-up calibration fed like the System would: asynchronous camera poses (20 Hz),
// sonar odometry poses and scans (5 Hz, 23 ms after the camera), landmarks once a second.
#include <catch2/catch.hpp>
#include <random>
#include <tuple>
#include <utility>

#include "synthetic_scene.h"
#include "viso/calib/sonar_camera_calibration.h"

using namespace viso;
using namespace viso::calib;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Feeds the session as the System would, from the camera trajectory T_WC_at (t in s) in the tank
// corner, until it is done or max_t: camera poses at 20 Hz, sonar odometry poses and (in the
// refined stage) scans 23 ms after every fourth frame, landmarks (the VIO's last ~15 s of
// features) once a second. Returns when the stage left Coarse and when it was done (-1: never).
template <class PoseAt>
std::pair<double, double> feed_session(SonarCameraCalibration& cal, const PoseAt& T_WC_at, double max_t,
                                       unsigned seed) {
  const test::TankScene tank = test::tank_corner();
  const Pose X = test::true_T_CSo();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const Pose T_WSo0 = T_WC_at(0.023) * X;
  std::vector<Vec3> landmarks;
  double t_coarse = -1, t_done = -1;
  for (int k = 0; k <= max_t * 20 && cal.stage() != Stage::Done; ++k) {
    const double t = k / 20.0;
    cal.add_camera_pose(sec_to_ns(t), T_WC_at(t));
    if (k % 20 == 0) {
      auto add = test::camera_landmarks(tank, T_WC_at(t), 150, 458.0, 752, 480, 8.0, 0.02, rng);
      landmarks.insert(landmarks.end(), add.begin(), add.end());
      if (landmarks.size() > 2250) landmarks.erase(landmarks.begin(), landmarks.begin() + 150);
      cal.set_landmarks(landmarks);
    }
    if (k % 4 == 0) {
      const double ts = t + 0.023;
      Vec6 d;
      for (int i = 0; i < 3; ++i) d(i) = 0.003 * n(rng), d(i + 3) = 0.1 * kDeg * n(rng);
      cal.add_sonar_pose(sec_to_ns(ts), retract_right(T_WSo0.inverse() * T_WC_at(ts) * X, d));
      if (cal.stage() == Stage::Refined)
        cal.add_sonar_scan(sec_to_ns(ts), test::sonar_scan(tank, T_WC_at(ts) * X, 128, 32, 0.02, rng));
    }
    const Stage before = cal.stage();
    if (cal.update()) {
      if (before == Stage::Coarse) t_coarse = t;
      if (cal.stage() == Stage::Done) t_done = t;
    }
  }
  return {t_coarse, t_done};
}

}  // namespace

TEST_CASE("start-up calibration: coarse, then refined, then a floored prior", "[calib][session]") {
  const Pose X = test::true_T_CSo();
  // Camera sweeps the tank corner: yaw and pitch (two rotation axes) and travel.
  auto T_WC_at = [](double t) {
    const Vec3 eye(1.2 + 0.5 * std::sin(0.21 * t), 1.8 + 0.5 * std::cos(0.17 * t), 1.1 + 0.25 * std::sin(0.33 * t));
    const Vec3 target(4.0 + 0.8 * std::sin(0.5 * t), 2.8 + 1.0 * std::sin(0.37 * t + 0.5),
                      0.5 + 0.6 * std::sin(0.61 * t));
    return test::look_at(eye, target);
  };
  SonarCameraCalibration cal;
  const auto [t_coarse, t_done] = feed_session(cal, T_WC_at, 90.0, 31);
  INFO(cal.status() << " coarse at " << t_coarse << " s, done at " << t_done << " s");
  REQUIRE(cal.coarse_result().ok);
  REQUIRE(cal.stage() == Stage::Done);
  REQUIRE(cal.refined_result().ok);
  const double coarse_r = rotation_angle_between(cal.coarse_result().T_CSo.R, X.R) / kDeg;
  const double coarse_t = (cal.coarse_result().T_CSo.p - X.p).norm();
  const double ref_r = rotation_angle_between(cal.refined_result().T_CSo.R, X.R) / kDeg;
  const double ref_t = (cal.refined_result().T_CSo.p - X.p).norm();
  INFO("coarse " << coarse_r << " deg " << coarse_t << " m (" << cal.coarse_data_s() << " s); refined " << ref_r
                 << " deg " << ref_t << " m (" << cal.refined_data_s() << " s)");
  CHECK(coarse_r < 1.0);
  CHECK(coarse_t < 0.05);
  CHECK(ref_r < 0.3);
  CHECK(ref_t < 0.01);
  const ExtrinsicPrior p = cal.prior();
  CHECK(p.source == "refined");
  CHECK(p.covariance(0, 0) >= 0.003 * 0.003);
  CHECK(p.covariance(5, 5) >= std::pow(0.1 * kDeg, 2));
  CalibrationFile f;
  cal.fill(&f);
  REQUIRE(f.coarse);
  REQUIRE(f.refined);
  CHECK(f.refined->data_s > 0.0);
  WARN("coarse " << coarse_r << " deg " << coarse_t << " m after " << cal.coarse_data_s() << " s; refined " << ref_r
                 << " deg " << ref_t << " m after " << cal.refined_data_s() << " s more");
}

TEST_CASE("start-up calibration never blocks on a mostly-yaw sweep: the translation from the prior",
          "[calib][session]") {
  const Pose X = test::true_T_CSo();
  // The camera yaws across the tank corner with little pitch: the hand-eye translation along the
  // yaw axis stays poorly constrained.
  auto T_WC_at = [](double t) {
    const Vec3 eye(1.2 + 0.4 * std::sin(0.21 * t), 1.8 + 0.4 * std::cos(0.17 * t), 1.1 + 0.1 * std::sin(0.33 * t));
    const double yaw = 0.62 + 0.5 * std::sin(0.45 * t);
    const Vec3 target = eye + Vec3(3.0 * std::cos(yaw), 3.0 * std::sin(yaw), -0.6 + 0.2 * std::sin(0.61 * t));
    return test::look_at(eye, target);
  };
  auto run = [&](double wait_s, double max_t, double* t_coarse, double* t_done) {
    CalibParams params;
    params.session.coarse_translation_wait_s = wait_s;
    SonarCameraCalibration cal(params);
    std::tie(*t_coarse, *t_done) = feed_session(cal, T_WC_at, max_t, 37);
    return cal;
  };
  double t_coarse = 0, t_done = 0;
  // The default: the coarse rotation and the prior's translation after 15 s, then the refined stage.
  const SonarCameraCalibration cal = run(CalibParams().session.coarse_translation_wait_s, 40.0, &t_coarse, &t_done);
  INFO(cal.status() << "; coarse at " << t_coarse << " s, done at " << t_done << " s");
  REQUIRE(cal.coarse_result().ok);
  CHECK(cal.coarse_result().translation_from_prior);
  CHECK(t_coarse >= CalibParams().session.coarse_translation_wait_s);
  REQUIRE(cal.stage() == Stage::Done);
  // Waiting for the translation instead: by then the coarse stage still waits, and says why.
  double t_c2 = 0, t_d2 = 0;
  const SonarCameraCalibration waiting = run(0.0, t_done, &t_c2, &t_d2);
  INFO(waiting.status());
  CHECK(waiting.stage() == Stage::Coarse);
  CHECK(waiting.status().find("translation poorly constrained") != std::string::npos);
  REQUIRE(cal.refined_result().ok);
  const double ref_r = rotation_angle_between(cal.refined_result().T_CSo.R, X.R) / kDeg;
  const double ref_t = (cal.refined_result().T_CSo.p - X.p).norm();
  INFO("refined " << ref_r << " deg, " << ref_t << " m");
  CHECK(ref_r < 1.0);
  CHECK(ref_t < 0.03);
  CalibrationFile f;
  cal.fill(&f);
  REQUIRE(f.coarse);
  CHECK(f.coarse->status.find("translation from the prior") != std::string::npos);
  CHECK(f.coarse->status.find("translation information") != std::string::npos);
}
