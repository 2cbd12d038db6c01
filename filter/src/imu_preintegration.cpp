#include "viso/filter/imu_preintegration.h"

namespace viso::filter {

void ImuPreintegration::integrate(const std::vector<ImuSample>& samples) {
  for (size_t k = 0; k + 1 < samples.size(); ++k) {
    const double dt = ns_to_sec(samples[k + 1].t_ns - samples[k].t_ns);
    if (!(dt > 0.0)) continue;
    const Vec3 w = 0.5 * (samples[k].gyro_radps + samples[k + 1].gyro_radps) - b_g_;
    const Vec3 a = 0.5 * (samples[k].accel_mps2 + samples[k + 1].accel_mps2) - b_a_;
    const Mat3 dR_k = so3_exp(w * dt);
    const Mat3 Jr = so3_right_jacobian(w * dt);
    // The step's accel is rotated by the mid-step rotation R_h = dR Exp(w dt / 2): the start's
    // rotation alone (the Euler scheme of Eq. 33) biases dv by 1/2 (w x a) dt per step, 1 cm/s
    // over a second at 0.5 rad/s.
    const Mat3 E_h = so3_exp(0.5 * w * dt);
    const Mat3 R_h = dR_ * E_h;
    const Mat3 J_h = E_h.transpose() * J_R_bg_ - so3_right_jacobian(0.5 * w * dt) * (0.5 * dt);
    const Mat3 a_x = skew(a);
    // Noise propagation (Eq. 62): the error [dtheta, dv, dp] of the step's start to its end.
    Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
    A.block<3, 3>(0, 0) = dR_k.transpose();
    A.block<3, 3>(3, 0) = -R_h * a_x * E_h.transpose() * dt;
    A.block<3, 3>(6, 0) = -0.5 * R_h * a_x * E_h.transpose() * dt * dt;
    A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
    Eigen::Matrix<double, 9, 3> B_g = Eigen::Matrix<double, 9, 3>::Zero(), B_a = Eigen::Matrix<double, 9, 3>::Zero();
    B_g.block<3, 3>(0, 0) = Jr * dt;
    B_a.block<3, 3>(3, 0) = R_h * dt;
    B_a.block<3, 3>(6, 0) = 0.5 * R_h * dt * dt;
    const double var_g = noise_.gyroscope_noise_density * noise_.gyroscope_noise_density / dt;
    const double var_a = noise_.accelerometer_noise_density * noise_.accelerometer_noise_density / dt;
    cov_ = A * cov_ * A.transpose() + var_g * B_g * B_g.transpose() + var_a * B_a * B_a.transpose();
    // Bias Jacobians (Appendix B, with the mid-step rotation), from the step's start values.
    J_p_ba_ += J_v_ba_ * dt - 0.5 * R_h * dt * dt;
    J_p_bg_ += J_v_bg_ * dt - 0.5 * R_h * a_x * J_h * dt * dt;
    J_v_ba_ -= R_h * dt;
    J_v_bg_ -= R_h * a_x * J_h * dt;
    J_R_bg_ = dR_k.transpose() * J_R_bg_ - Jr * dt;
    // The means.
    dp_ += dv_ * dt + 0.5 * R_h * a * dt * dt;
    dv_ += R_h * a * dt;
    dR_ = dR_ * dR_k;
    dt_s_ += dt;
  }
}

}  // namespace viso::filter
