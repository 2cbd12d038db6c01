// The dynamic initialiser (visual-inertial alignment) on the feature-level synthetic world,
// which moves from its first sample: gravity, velocity and gyro bias against the truth.
#include <catch2/catch.hpp>
#include <cmath>

#include "viso/sim/feature_world.h"
#include "viso/vision/dynamic_initializer.h"

using namespace viso;

namespace {

struct Outcome {
  filter::InitResult r;
  Mat3 R_true;
  Vec3 v_true, bg_true;
};

Outcome align(const sim::FeatureWorld& world, double at_s, const vision::DynamicInitParams& p = {}) {
  vision::DynamicInitializer init(p, world.rig(), world.config().noise, 9.81);
  filter::ImuBuffer buffer(10.0);
  std::size_t ii = 0;
  Outcome out;
  for (const vision::FrameTracks& fr : world.frames()) {
    // The IMU up to the frame (plus the true time offset, as a driver delivers it).
    while (ii < world.imu().size() && world.imu()[ii].t_ns <= fr.t_ns + sec_to_ns(0.02)) buffer.push(world.imu()[ii++]);
    init.add_frame(fr);
    if (ns_to_sec(fr.t_ns - world.frames().front().t_ns) < at_s) continue;
    out.r = init.try_initialize(buffer);
    Vec3 p, a, w;
    const double t = ns_to_sec(out.r.t_ns - world.imu().front().t_ns);
    world.truth(t, &out.R_true, &p, &out.v_true, &a, &w);
    for (const auto& ts : world.truth_at_imu())
      if (ts.t_ns <= out.r.t_ns) out.bg_true = ts.x.b_g;
    return out;
  }
  return out;
}

}  // namespace

TEST_CASE("dynamic initialiser: gravity, velocity and gyro bias from 2 s of moving stereo", "[filter][init][dynamic]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    sim::FeatureWorldConfig cfg;
    cfg.duration_s = 4.0;
    cfg.seed = seed;
    const sim::FeatureWorld world(cfg);
    const Outcome o = align(world, 2.1);
    INFO("seed " << seed << ": " << o.r.reason);
    REQUIRE(o.r.ok);
    // Roll and pitch: the body's z axis in the world, against the truth.
    const Vec3 z_est = o.r.x.R_WI.transpose() * Vec3::UnitZ(), z_true = o.R_true.transpose() * Vec3::UnitZ();
    const double tilt_err = std::acos(std::min(1.0, z_est.dot(z_true)));
    // Velocity in the body frame (the world's yaw is the odometry's own).
    const Vec3 v_err = o.r.x.R_WI.transpose() * o.r.x.v_IinW - o.R_true.transpose() * o.v_true;
    const double speed = o.v_true.norm();
    INFO("tilt error " << tilt_err << " rad, velocity error " << v_err.norm() << " m/s of " << speed
                       << ", gyro bias error " << (o.r.x.b_g - o.bg_true).norm());
    CHECK(speed > 0.1);  // a moving start
    CHECK(tilt_err < 0.01);
    CHECK(v_err.norm() < 0.05);
    CHECK((o.r.x.b_g - o.bg_true).norm() < 5e-3);
    // The stated uncertainty covers the errors (3 sigma, per the state's own P).
    const double s_tilt = std::sqrt(o.r.P(0, 0)), s_v = std::sqrt(o.r.P(6, 6));
    CHECK(tilt_err < 3.0 * std::sqrt(2.0) * s_tilt);
    CHECK(v_err.norm() < 3.0 * std::sqrt(3.0) * s_v);
  }
}

TEST_CASE("dynamic initialiser: refuses too short a window and wrong gravity", "[filter][init][dynamic]") {
  sim::FeatureWorldConfig cfg;
  cfg.duration_s = 3.0;
  const sim::FeatureWorld world(cfg);
  CHECK(align(world, 1.0).r.reason.find("waiting") != std::string::npos);
  // Told the wrong gravity by 10 %: the unconstrained fit says so.
  vision::DynamicInitializer init({}, world.rig(), world.config().noise, 9.81 * 1.1);
  filter::ImuBuffer buffer(10.0);
  std::size_t ii = 0;
  filter::InitResult r;
  for (const vision::FrameTracks& fr : world.frames()) {
    while (ii < world.imu().size() && world.imu()[ii].t_ns <= fr.t_ns + sec_to_ns(0.02)) buffer.push(world.imu()[ii++]);
    init.add_frame(fr);
    r = init.try_initialize(buffer);
  }
  INFO(r.reason);
  CHECK_FALSE(r.ok);
  CHECK(r.reason.find("gravity from the alignment") != std::string::npos);
}
