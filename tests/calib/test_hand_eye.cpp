// Coarse stage: hand-eye A X = X B (paper Eq. 4) against synthetic truth.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <random>

#include "synthetic_scene.h"
#include "viso/calib/coarse_calibrator.h"
#include "viso/calib/hand_eye.h"

using namespace viso;
using namespace viso::calib;

namespace {

constexpr double kDeg = M_PI / 180.0;

Pose noisy(const Pose& T, double sigma_t, double sigma_r, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec6 d;
  for (int k = 0; k < 3; ++k) d(k) = sigma_t * n(rng);
  for (int k = 3; k < 6; ++k) d(k) = sigma_r * n(rng);
  return retract_right(T, d);
}

// Relative sonar motions B with random axes (or the given mode), A = X B X^-1, both noisy.
enum class Mode { General, PureTranslation, OneAxis };
std::vector<RelativeMotion> motions(const Pose& X, int n, Mode mode, double sigma_t, double sigma_r,
                                    std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<RelativeMotion> out;
  for (int i = 0; i < n; ++i) {
    Vec3 axis(U(rng), U(rng), U(rng));
    if (mode == Mode::OneAxis) axis = Vec3(0.2, 0.1, 1.0);  // one fixed axis
    const double angle = mode == Mode::PureTranslation ? 0.0 : (10.0 + 20.0 * std::abs(U(rng))) * kDeg;
    const Pose B(so3_exp(axis.normalized() * angle), Vec3(0.4 * U(rng), 0.4 * U(rng), 0.4 * U(rng)));
    const Pose A = X * B * X.inverse();
    out.push_back({noisy(A, sigma_t, sigma_r, rng), noisy(B, sigma_t, sigma_r, rng)});
  }
  return out;
}

Vec6 error_of(const Pose& est, const Pose& truth) {  // right-perturbation error, truth = est*Exp(e)
  const Pose E = est.inverse() * truth;
  Vec6 e;
  e.head<3>() = E.p;
  e.tail<3>() = so3_log(E.R);
  return e;
}

}  // namespace

TEST_CASE("hand-eye residual Jacobian matches numerical differentiation", "[calib][hand_eye]") {
  std::mt19937 rng(3);
  const Pose X = test::true_T_CSo();
  const auto ms = motions(X, 5, Mode::General, 0.01, 0.01, rng);
  const Pose Xe = retract_right(X, (Vec6() << 0.02, -0.03, 0.01, 0.05, -0.02, 0.03).finished());
  for (const auto& m : ms) {
    Mat6 J;
    const Vec6 r0 = hand_eye_residual(m, Xe, &J);
    Mat6 Jn;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vec6 d = Vec6::Zero();
      d(k) = h;
      Jn.col(k) = (hand_eye_residual(m, retract_right(Xe, d)) - hand_eye_residual(m, retract_right(Xe, -d))) / (2 * h);
    }
    (void)r0;
    CHECK((J - Jn).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("hand-eye is exact on noise-free motions", "[calib][hand_eye]") {
  std::mt19937 rng(1);
  const Pose X = test::true_T_CSo();
  const auto ms = motions(X, 20, Mode::General, 0.0, 0.0, rng);
  HandEyeParams p;
  const HandEyeResult r = solve_hand_eye(ms, p);
  REQUIRE(r.ok);
  CHECK(rotation_angle_between(r.T_CSo_closed_form.R, X.R) < 1e-9);
  CHECK((r.T_CSo_closed_form.p - X.p).norm() < 1e-9);
  CHECK(rotation_angle_between(r.T_CSo.R, X.R) < 1e-9);
  CHECK((r.T_CSo.p - X.p).norm() < 1e-9);
}

TEST_CASE("hand-eye with noise: unbiased, within the noise-derived bound, covariance consistent", "[calib][hand_eye]") {
  // Monte-Carlo over seeds: per-motion noise 5 mm / 0.2 deg on both A and B.
  const double sigma_t = 0.005, sigma_r = 0.2 * kDeg;
  HandEyeParams p;
  p.translation_sigma_m = sigma_t * std::sqrt(2.0);
  p.rotation_sigma_deg = sigma_r * std::sqrt(2.0) / kDeg;
  const Pose X = test::true_T_CSo();
  const int runs = 40;
  std::vector<Vec6> errs;
  double nees_sum = 0.0;
  int outside_own = 0;
  for (int s = 0; s < runs; ++s) {
    std::mt19937 rng(100 + s);
    const HandEyeResult r = solve_hand_eye(motions(X, 40, Mode::General, sigma_t, sigma_r, rng), p);
    REQUIRE(r.ok);
    const Vec6 e = error_of(r.T_CSo, X);
    errs.push_back(e);
    nees_sum += e.dot(r.covariance.ldlt().solve(e));
    for (int k = 0; k < 6; ++k) outside_own += std::abs(e(k)) > 3.0 * std::sqrt(r.covariance(k, k));
  }
  Vec6 mean = Vec6::Zero(), var = Vec6::Zero();
  for (const auto& e : errs) mean += e / runs;
  for (const auto& e : errs) var += (e - mean).cwiseAbs2() / (runs - 1);
  // Unbiased: every component's mean error within 3 standard errors.
  for (int k = 0; k < 6; ++k) CHECK(std::abs(mean(k)) < 3.0 * std::sqrt(var(k) / runs) + 1e-12);
  // Each run within 3 sigma of the spread (all six components, empirical sigma).
  int outside = 0;
  for (const auto& e : errs)
    for (int k = 0; k < 6; ++k) outside += std::abs(e(k) - mean(k)) > 3.0 * std::sqrt(var(k));
  CHECK(outside <= 3);  // 240 draws, P(|z| > 3) = 0.27 %: expect < 1
  // Covariance consistency: mean NEES of 6-dof errors within the chi-square 99 % band
  // (240 dof: [190.0, 294.6]) widened by 25 % for the approximate residual scaling.
  const double mean_nees = nees_sum / runs;
  INFO("mean NEES " << mean_nees);
  CHECK(mean_nees > 0.75 * 190.0 / runs);
  CHECK(mean_nees < 1.25 * 294.6 / runs);
  // Each run against its own reported 3-sigma (all six components).
  CHECK(outside_own <= 3);
  // Analytic bound for the rotation: each motion of angle >= 10 deg constrains the two axes
  // perpendicular to its own with sensitivity >= 2 sin(theta / 2) ~ theta, so per axis
  // sigma <= sigma_res / (theta_min sqrt(2 N / 3)), sigma_res = sqrt(2) sigma_r.
  const double bound_r = std::sqrt(2.0) * sigma_r / (10.0 * kDeg * std::sqrt(2.0 * 40 / 3.0));
  for (int k = 3; k < 6; ++k) CHECK(std::sqrt(var(k)) < bound_r);
}

TEST_CASE("degenerate motion is detected and not solved", "[calib][hand_eye]") {
  std::mt19937 rng(7);
  const Pose X = test::true_T_CSo();
  HandEyeParams p;
  SECTION("pure translation") {
    const HandEyeResult r = solve_hand_eye(motions(X, 40, Mode::PureTranslation, 0.002, 0.001, rng), p);
    CHECK_FALSE(r.ok);
    CHECK(r.reason.find("no rotation") != std::string::npos);
  }
  SECTION("rotation about one axis") {
    const HandEyeResult r = solve_hand_eye(motions(X, 40, Mode::OneAxis, 0.002, 0.001, rng), p);
    CHECK_FALSE(r.ok);
    CHECK(r.reason.find("one axis") != std::string::npos);
    CHECK(r.excitation.rotation_sv_deg(0) > 50.0);
    CHECK(r.excitation.rotation_sv_deg(1) < 2.0);
  }
  SECTION("too few motions") {
    const HandEyeResult r = solve_hand_eye(motions(X, 5, Mode::General, 0.002, 0.001, rng), p);
    CHECK_FALSE(r.ok);
    CHECK(r.reason.find("not yet") == 0);
  }
}

TEST_CASE("hand-eye is robust to outlier motions", "[calib][hand_eye]") {
  std::mt19937 rng(11);
  const Pose X = test::true_T_CSo();
  auto ms = motions(X, 60, Mode::General, 0.003, 0.1 * kDeg, rng);
  for (int i = 0; i < 60; i += 10) ms[i].B = noisy(ms[i].B, 0.3, 0.0, rng);  // 10 % bad (30 cm)
  HandEyeParams p;
  p.max_whitened_rms = 50.0;
  const HandEyeResult r = solve_hand_eye(ms, p);
  REQUIRE(r.ok);
  CHECK(r.inliers <= 55);
  CHECK(rotation_angle_between(r.T_CSo.R, X.R) / kDeg < 0.2);
  CHECK((r.T_CSo.p - X.p).norm() < 0.01);
  // The robust refinement beats the closed form, which weights the outliers fully.
  CHECK((r.T_CSo.p - X.p).norm() < (r.T_CSo_closed_form.p - X.p).norm());
}

TEST_CASE("coarse calibrator pairs asynchronous poses and waits for excitation", "[calib][hand_eye]") {
  // Smooth rig trajectory: camera poses at 20 Hz, sonar poses at 5 Hz offset by 23 ms.
  const Pose X = test::true_T_CSo();
  auto T_WC_at = [](double t) {
    const Vec3 phi(0.35 * std::sin(0.7 * t), 0.30 * std::sin(0.45 * t + 1.0), 0.6 * std::sin(0.25 * t));
    return Pose(so3_exp(phi), Vec3(1.5 * std::sin(0.2 * t), 1.0 * std::cos(0.3 * t), 0.3 * t / 10));
  };
  const Pose T_WSo0 = T_WC_at(0.0) * X;
  CoarseCalibrator cal;
  bool was_not_yet = false;
  HandEyeResult r;
  for (int k = 0; k <= 60 * 20; ++k) {
    const double t = k / 20.0;
    cal.add_camera_pose(sec_to_ns(t), T_WC_at(t));
    const double ts = std::floor(t * 5.0) / 5.0 + 0.023;  // sonar ping after this camera pose
    if (k % 4 == 0 && ts <= 60.0) cal.add_sonar_pose(sec_to_ns(ts), T_WSo0.inverse() * T_WC_at(ts) * X);
    if (k == 40) {  // after 2 s: not yet
      r = cal.solve();
      was_not_yet = !r.ok && r.reason.find("not yet") == 0;
    }
  }
  CHECK(was_not_yet);
  r = cal.solve();
  INFO(r.reason);
  REQUIRE(r.ok);
  CHECK(cal.data_seconds() > 50.0);
  // Linear interpolation of the camera at sonar times is the only error source here.
  CHECK(rotation_angle_between(r.T_CSo.R, X.R) / kDeg < 0.2);
  CHECK((r.T_CSo.p - X.p).norm() < 0.01);
}

TEST_CASE("non-finite poses are ignored, not propagated", "[calib][hand_eye]") {
  const Pose X = test::true_T_CSo();
  std::mt19937 rng(5);
  CoarseCalibrator cal;
  Pose bad;
  bad.p = Vec3(std::nan(""), 0, 0);
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.2;
    const Pose T_WC(so3_exp(Vec3(0.4 * std::sin(0.9 * t), 0.4 * std::cos(0.7 * t), 0.3 * std::sin(0.3 * t))),
                    Vec3(std::sin(0.2 * t), std::cos(0.25 * t), 0.1 * t));
    cal.add_pair(sec_to_ns(t), k % 17 == 5 ? bad : T_WC, (X.inverse() * T_WC * X));
    cal.add_sonar_pose(sec_to_ns(t + 0.01), bad);
  }
  const HandEyeResult r = cal.solve();
  REQUIRE(r.ok);
  for (const auto& m : cal.motions()) REQUIRE(m.A.p.allFinite());
  CHECK(rotation_angle_between(r.T_CSo.R, X.R) < 1e-6);
  CHECK((r.T_CSo.p - X.p).norm() < 1e-6);
}

TEST_CASE("hand-eye on a mostly-yaw loop: the rotation from the motions, the translation from the prior",
          "[calib][hand_eye]") {
  // A loop: yaw of 10-30 deg per motion about the camera's vertical, with a few degrees of roll
  // and pitch. The rotation is excited about two axes, but (R_A - I) t = 0 along the yaw axis:
  // the translation is poorly constrained there.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Pose X = test::true_T_CSo();
  const Vec3 yaw_C(0.0, -1.0, 0.0);  // the camera's y points down: yaw is about it
  std::vector<RelativeMotion> ms;
  for (int i = 0; i < 60; ++i) {
    const Vec3 phi_A = yaw_C * (10.0 + 20.0 * std::abs(U(rng))) * kDeg * (U(rng) > 0 ? 1 : -1) +
                       Vec3(U(rng), 0.0, U(rng)) * 4.0 * kDeg;
    const Pose A(so3_exp(phi_A), Vec3(0.5 * U(rng), 0.05 * U(rng), 0.5 * U(rng)));
    const Pose B = X.inverse() * A * X;
    ms.push_back({noisy(A, 0.002, 0.001, rng), noisy(B, 0.002, 0.001, rng)});
  }
  HandEyeParams p;
  const HandEyeResult blocked = solve_hand_eye(ms, p);
  INFO(blocked.reason << " | " << blocked.excitation.observable);
  REQUIRE_FALSE(blocked.ok);
  CHECK(blocked.reason.find("translation poorly constrained") != std::string::npos);
  CHECK(blocked.excitation.rotation_sufficient);
  // What the motions leave unconstrained is stated: the yaw axis, for the translation.
  CHECK(std::abs(blocked.excitation.weakest_translation_dir.dot(yaw_C)) > 0.95);

  TranslationPrior prior;  // zero, 0.3 m: the sonar within ~30 cm of the camera
  const HandEyeResult r = solve_hand_eye(ms, p, &prior);
  REQUIRE(r.ok);
  CHECK(r.translation_from_prior);
  const Vec6 e = error_of(r.T_CSo, X);
  INFO("rotation error " << e.tail<3>().norm() / kDeg << " deg, translation error " << e.head<3>().transpose());
  CHECK(e.tail<3>().norm() < 0.3 * kDeg);
  // Across the yaw axis the motions fix the translation; along it the prior pulls it towards 0.
  const Vec3 t_err = r.T_CSo.p - X.p;
  const Vec3 across = t_err - t_err.dot(yaw_C) * yaw_C;
  CHECK(across.norm() < 0.02);
  // The stated sigma is largest along the yaw axis, and covers the error there.
  const Mat3 Ct = r.T_CSo.R * r.covariance.topLeftCorner<3, 3>() * r.T_CSo.R.transpose();  // camera frame
  const double s_along = std::sqrt(yaw_C.dot(Ct * yaw_C));
  const Eigen::SelfAdjointEigenSolver<Mat3> es(Ct);
  CHECK(s_along > 0.9 * std::sqrt(es.eigenvalues()(2)));
  CHECK(std::abs(t_err.dot(yaw_C)) < 3.0 * s_along + 0.002);
}
