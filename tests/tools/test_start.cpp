// Start-up through the whole System (run_sequence) on short simulated tank sequences: a still
// start on a vibrating vehicle initialises within 1 s from stillness, a start moving from the
// first sample initialises by the visual-inertial alignment, and both then track the truth.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../common/process_temp_dir.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/run.h"

namespace {

// Simulates c, runs `mode` on it (no map, no plots) and reads its report.json.
viso::RunResult run_start(const viso::sim::SimConfig& c, const std::string& name, const std::string& mode,
                          nlohmann::json* report) {
  const auto dir = viso_test::process_temp_dir() / name;
  std::filesystem::remove_all(dir);
  viso::sim::simulate_sequence(c, (dir / "seq").string());
  viso::RunOptions o;
  o.sequence = (dir / "seq").string();
  o.out_dir = (dir / "run").string();
  o.config.run.mode = mode;
  o.config.run.build_map = false;
  o.write_map = false;
  o.plots = false;
  const viso::RunResult r = viso::run_sequence(o);
  std::ifstream jf(o.out_dir + "/report.json");
  *report = nlohmann::json::parse(jf);
  return r;
}

}  // namespace

TEST_CASE("a still start with rotor vibration on the IMU initialises within 1 s and tracks", "[start][integration]") {
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = 4;
  c.imu.vibration_accel_mps2 = {0.4, 1.5, 0.22};  // the real EuRoC recording's level
  c.imu.vibration_gyro_radps = {0.11, 0.02, 0.027};
  c.imu.vibration_hz = 18.0;
  nlohmann::json j;
  const viso::RunResult r = run_start(c, "start_rotor", "vio", &j);
  INFO(r.init_status);
  CHECK(r.init_status.find("still for 1.00 s") != std::string::npos);
  CHECK(r.init_after_s <= 1.0 + 0.01);
  // Standing still for 3 s: the camera confirms it, and the vibrating IMU gets its ZUPTs.
  CHECK(j["counts"]["zero_velocity_updates_vibrating"].get<long long>() >= 10);
  REQUIRE(r.accuracy);
  INFO("ATE " << r.accuracy->ate.trans.rmse << " m, " << r.trans_rmse_percent << " %");
  CHECK(r.accuracy->ate.trans.rmse < 0.02);
}

TEST_CASE("a start moving from the first sample initialises by the alignment and tracks", "[start][integration]") {
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = 5;
  c.trajectory.still_s = 0.0;
  c.trajectory.ramp_s = 0.2;
  nlohmann::json j;
  const viso::RunResult r = run_start(c, "start_moving", "vio", &j);
  INFO(r.init_status);
  CHECK(r.init_status.find("dynamic: visual-inertial alignment") != std::string::npos);
  // The 2 s window of tracks, once the static initialiser has seen the motion.
  CHECK(r.init_after_s <= 2.5);
  CHECK(r.event_counts.count("start_while_moving") == 0);  // not the fallback
  REQUIRE(r.accuracy);
  INFO("ATE " << r.accuracy->ate.trans.rmse << " m, " << r.trans_rmse_percent << " %");
  CHECK(r.accuracy->ate.trans.rmse < 0.03);
}

TEST_CASE("sio: a start moving from the first sample initialises from the sonar odometry and tracks",
          "[start][integration]") {
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 12.0;
  c.seed = 3;
  c.trajectory.still_s = 0.0;
  c.trajectory.ramp_s = 0.2;
  c.camera.enabled = false;  // SIO: the sonar alone sees the motion
  nlohmann::json j;
  const viso::RunResult r = run_start(c, "start_moving_sio", "sio", &j);
  INFO(r.init_status);
  // The cruise at constant velocity passes the IMU's still test; the odometry's motion refuses
  // it, and after its 3 s window the sonar-inertial alignment starts the filter.
  CHECK(r.init_status.find("dynamic (sonar): sonar-inertial alignment") != std::string::npos);
  CHECK(r.init_after_s <= 3.5);
  CHECK(r.event_counts.count("start_while_moving") == 0);
  REQUIRE(r.accuracy);
  INFO("ATE " << r.accuracy->ate.trans.rmse << " m, " << r.trans_rmse_percent << " %");
  CHECK(r.accuracy->ate.trans.rmse < 0.05);
}
