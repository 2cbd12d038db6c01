// `viso run --mode vio` on the real EuRoC folder (tests/data/euroc_v1_01_micro, V1_01_easy's
// first 4.75 s of images: the MAV stands on the ground with its rotors spinning, 145 s of IMU).
// With its own sensor.yaml files and the default config: every file read, the four cam1 rows
// without an image named, initialised from standing still on real (vibrating) sensor data within
// the first full 1 s window, and the drift against the ground truth at most 1 cm over the images.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../common/process_temp_dir.h"
#include "viso/io/trajectory_io.h"
#include "viso/tools/run.h"

namespace {

const std::string kEuroc = std::string(VISO_TEST_DATA) + "/euroc_v1_01_micro";
constexpr viso::TimeNs kFirstImuNs = 1403715273262142976LL;   // imu0/data.csv, first row
constexpr viso::TimeNs kLastImageNs = 1403715277962142976LL;  // cam0/data.csv, last row

int count_containing(const std::vector<std::string>& v, const std::string& s) {
  int n = 0;
  for (const auto& x : v) n += x.find(s) != std::string::npos ? 1 : 0;
  return n;
}

}  // namespace

TEST_CASE("real EuRoC: vio initialises while still on a vibrating MAV and drifts under 1 cm", "[euroc][integration]") {
  const viso_test::ScopedTempDir out("euroc_run");
  viso::RunOptions o;
  o.sequence = kEuroc;
  o.out_dir = out.dir;
  o.config.run.mode = "vio";
  o.plots = false;
  const viso::RunResult r = viso::run_sequence(o);
  INFO(r.init_status);
  for (const auto& w : r.warnings) INFO(w);

  // The reader's notes: the four cam1 rows without a cam0 partner, and the IMU after the last
  // image, which the run does not use (it ends with the last camera frame).
  CHECK(count_containing(r.warnings, "has no cam0 row with the same timestamp; cam1 row not used") == 4);
  CHECK(count_containing(r.warnings, "28179 IMU samples (140.9 s) after the last camera measurement") == 1);
  CHECK(r.sequence_s == Approx(viso::ns_to_sec(kLastImageNs - kFirstImuNs)).margin(0.01));

  // Still from the first full window on: the rotors' 17-21 Hz vibration (accel std 1.1 m/s^2)
  // is averaged out by the low-pass, and the camera confirms the stillness for the ZUPTs.
  CHECK(r.init_status.find("still for 1.00 s") != std::string::npos);
  const viso::Trajectory est = viso::read_tum(out.dir + "/trajectory.txt");
  REQUIRE(est.size() >= 70);  // 95 frames, the first 20 before the 1 s window is full
  CHECK(viso::ns_to_sec(est.poses.front().t_ns - kFirstImuNs) <= 1.0 + 0.05 + 1e-6);
  CHECK(est.poses.back().t_ns == kLastImageNs);
  CHECK(r.event_counts.count("vision_lost") == 0);
  std::ifstream jf(out.dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  CHECK(j["counts"]["zero_velocity_updates_vibrating"].get<long long>() >= 20);

  // Drift: the estimate's displacement from its first pose against the ground truth's, in the
  // ground truth's frame (rotation from the first pair of orientations).
  const viso::Trajectory gt = viso::read_euroc_csv(kEuroc + "/mav0/state_groundtruth_estimate0/data.csv");
  REQUIRE(gt.size() > 1000);
  auto gt_at = [&](viso::TimeNs t) {
    const viso::StampedPose* best = nullptr;
    for (const auto& p : gt.poses)
      if (!best || std::llabs(p.t_ns - t) < std::llabs(best->t_ns - t)) best = &p;
    REQUIRE(std::llabs(best->t_ns - t) < 5000000);
    return best->T_WB;
  };
  const viso::Pose g0 = gt_at(est.poses.front().t_ns), e0 = est.poses.front().T_WB;
  const viso::Mat3 R_ge = g0.R * e0.R.transpose();
  double drift_max = 0.0;
  for (const auto& p : est.poses) {
    const viso::Pose g = gt_at(p.t_ns);
    const viso::Vec3 d = (g.p - g0.p) - R_ge * (p.T_WB.p - e0.p);
    drift_max = std::max(drift_max, d.norm());
  }
  INFO("largest drift over the images " << drift_max << " m");
  CHECK(drift_max <= 0.01);
}
