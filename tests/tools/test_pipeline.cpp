// End to end: a short simulated tank sequence through the whole System (run_sequence), in each
// mode, checked against the simulator's ground truth. Bounds are loose multiples of what the
// noise allows over 12 s; a broken frame convention, a wrong extrinsic or a diverging filter
// breaks them by orders of magnitude.
#include <catch2/catch.hpp>
#include "../common/file_bytes.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include "../common/process_temp_dir.h"

#include "viso/estimator/system_config.h"
#include "viso/io/config.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/run.h"

namespace fs = std::filesystem;

namespace {

// One sequence per process (a shared folder would be written by one case while another reads or
// removes it), removed at exit.
fs::path process_dir() {
  static const viso_test::ScopedTempDir d("pipeline");
  return d.dir;
}

const std::string& short_sequence() {
  static const std::string dir = [] {
    const fs::path d = process_dir() / "seq";
    viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
    c.duration_s = 12.0;
    c.seed = 11;
    c.depth.enabled = false;  // a sequence without the navigation sensors
    c.dvl.enabled = false;
    viso::sim::simulate_sequence(c, d.string());
    return d.string();
  }();
  return dir;
}

// Runs `mode` on the sequence folder seq, writing to process_dir() / out_name (no plots).
viso::RunResult run_on(const std::string& seq, const std::string& mode, bool build_map, const std::string& out_name) {
  viso::RunOptions o;
  o.sequence = seq;
  o.out_dir = (process_dir() / out_name).string();
  o.config.run.mode = mode;
  o.config.run.build_map = build_map;
  o.plots = false;
  return viso::run_sequence(o);
}
viso::RunResult run_mode(const std::string& mode, bool build_map, const std::string& out_name) {
  return run_on(short_sequence(), mode, build_map, out_name);
}
viso::RunResult run_mode(const std::string& mode) { return run_mode(mode, mode == "viso", mode); }

}  // namespace

TEST_CASE("VIO on a short simulated tank sequence tracks the ground truth", "[pipeline][integration]") {
  const viso::RunResult r = run_mode("vio");
  REQUIRE(r.accuracy);
  INFO("VIO: " << r.accuracy->ate.trans.rmse << " m, " << r.accuracy->ate.rot.rmse << " deg over " << r.path_length_m
               << " m");
  CHECK(r.path_length_m > 1.0);
  CHECK(r.accuracy->ate.trans.rmse < 0.10);
  CHECK(r.accuracy->ate.rot.rmse < 2.0);
  CHECK(r.poses > 150);
  // The SE(3) figure: a superset of the 4-DoF alignment fits the positions at least as well.
  CHECK(r.trans_rmse_se3_m > 0.0);
  CHECK(r.trans_rmse_se3_m <= r.accuracy->ate.trans.rmse * (1 + 1e-9));
  // The filter's own uncertainty must cover its error (NEES of position, 3 DoF).
  REQUIRE(r.accuracy->nees);
  CHECK(r.accuracy->nees->mean_pos < 30.0);
  for (const char* f : {"trajectory.txt", "trajectory_imu.txt", "calibration.yaml", "report.json", "report.md"})
    CHECK(fs::exists(fs::path(process_dir() / "vio") / f));
}

TEST_CASE("VIO through a fisheye (equidistant) lens tracks the ground truth", "[pipeline][integration]") {
  // The simulator renders through the lens model the sequence's sensor.yaml then declares; the
  // reader, the front-end and the MSCKF's row whitening take it from there.
  const fs::path seq = process_dir() / "seq_fisheye";
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = 12;
  c.camera.fu = c.camera.fv = 350.0;  // about 125 x 90 deg
  c.camera.distortion_model = "equidistant";
  c.camera.distortion = {-0.013, 0.002, -0.0005, 0.0001};
  viso::sim::simulate_sequence(c, seq.string());
  const viso::RunResult r = run_on(seq.string(), "vio", false, "vio_fisheye");
  REQUIRE(r.accuracy);
  INFO("VIO fisheye: " << r.accuracy->ate.trans.rmse << " m, " << r.accuracy->ate.rot.rmse << " deg over "
                       << r.path_length_m << " m");
  CHECK(r.path_length_m > 1.0);
  CHECK(r.accuracy->ate.trans.rmse < 0.05);
  CHECK(r.accuracy->ate.rot.rmse < 1.0);
  REQUIRE(r.accuracy->nees);
  CHECK(r.accuracy->nees->mean_pos < 30.0);
}

TEST_CASE("VIO through a blackout: the report says when the vision was lost and when it came back",
          "[pipeline][integration]") {
  // The camera goes black from 4 to 7 s. Vision must be reported lost within a second of the
  // start (lost_after_frames weak frames, 0.5 s at 20 Hz), not regained before the light is back,
  // and regained within 2 s after it (after 3 s on the IMU alone the first tracks disagree with
  // the state, and the window of rejected features takes up to a second to clear).
  const fs::path seq = process_dir() / "seq_blackout";
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = 13;
  c.water.blackout_s = {4.0, 7.0};
  viso::sim::simulate_sequence(c, seq.string());
  const viso::RunResult r = run_on(seq.string(), "vio", false, "vio_blackout");
  REQUIRE(r.accuracy);
  std::vector<std::pair<double, bool>> events;  // (t_s, lost)
  std::string all;
  for (const std::string& w : r.warnings) {
    all += w + "; ";
    const bool lost = w.find("vision lost") != std::string::npos, back = w.find("vision regained") != std::string::npos;
    if (!lost && !back) continue;
    const double t = std::stod(w.substr(w.find("t = ") + 4));
    events.emplace_back(t, lost);
  }
  INFO("warnings: " << all);
  REQUIRE(events.size() >= 2);
  CHECK(events.front().second);
  const double start_s = viso::ns_to_sec(c.start_time_ns);  // the first IMU sample
  CHECK(events.front().first - start_s > 4.0);
  CHECK(events.front().first - start_s < 5.0);
  CHECK_FALSE(events[1].second);
  CHECK(events[1].first - start_s > 7.0);
  CHECK(events[1].first - start_s < 9.0);  // tracks restart at once; the rejected share then settles
  CHECK(events.size() == 2);
  // Through 3 s without vision the IMU carries the pose; the run stays bounded.
  CHECK(r.accuracy->ate.trans.rmse < 0.15);
}

TEST_CASE("SIO and VISO on the same sequence, with the map", "[pipeline][integration]") {
  const viso::RunResult sio = run_mode("sio");
  REQUIRE(sio.accuracy);
  INFO("SIO: " << sio.accuracy->ate.trans.rmse << " m, " << sio.accuracy->ate.rot.rmse << " deg");
  CHECK(sio.accuracy->ate.trans.rmse < 0.06);  // 1.6 cm measured
  // Building the map reads the camera for colour only: the SIO estimate stays the same, pose for
  // pose (the images' poses are predicted, not propagated into the filter).
  const viso::RunResult sio_map = run_mode("sio", true, "sio_map");
  REQUIRE(sio_map.map_metrics);
  const std::string traj = viso_test::file_bytes(process_dir() / "sio" / "trajectory.txt");
  CHECK(traj.size() > 1000);
  CHECK(traj == viso_test::file_bytes(process_dir() / "sio_map" / "trajectory.txt"));
  const viso::RunResult viso = run_mode("viso");
  REQUIRE(viso.accuracy);
  INFO("VISO: " << viso.accuracy->ate.trans.rmse << " m, " << viso.accuracy->ate.rot.rmse << " deg");
  CHECK(viso.accuracy->ate.trans.rmse < 0.03);  // 0.3 cm measured
  REQUIRE(viso.map_metrics);
  INFO("map: " << viso.map_metrics->accuracy_mean_m << " m mean, completeness " << viso.map_metrics->completeness);
  CHECK(viso.map_metrics->accuracy_mean_m < 0.15);
  CHECK(viso.map_metrics->completeness > 0.5);
  const fs::path out = process_dir() / "viso";
  for (const char* f : {"map.ot", "map_cloud.ply", "map_mesh.ply"}) CHECK(fs::exists(out / f));
  std::ifstream in(out / "report.json");
  const auto j = nlohmann::json::parse(in);
  CHECK(j["counts"]["sonar_updates"].get<long long>() > 20);
  CHECK(j["counts"]["visual_updates"].get<long long>() > 100);
  // Without the map the images are read as grey; with it, as colour with grey copies made by the
  // reader: the front-end sees the same pixels, and the trajectory is the same, pose for pose.
  run_mode("viso", false, "viso_nomap");
  const std::string with_map = viso_test::file_bytes(out / "trajectory.txt");
  CHECK(with_map.size() > 1000);
  CHECK(with_map == viso_test::file_bytes(process_dir() / "viso_nomap" / "trajectory.txt"));
}

TEST_CASE("config/default.yaml is the dump of the defaults and loads back", "[config]") {
  const std::string path = std::string(VISO_SOURCE_DIR) + "/config/default.yaml";
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  // The file is `viso config` output: one comment line, then the dump.
  const std::string body = text.substr(text.find('\n') + 1);
  CHECK(body == viso::config::dump_yaml(viso::SystemConfig{}));
  CHECK_NOTHROW(viso::load_system_config(path));
}

TEST_CASE("a config with an unknown key or a bad mode is refused by name", "[config]") {
  const fs::path p = viso_test::process_temp_dir() / "viso_bad_config.yaml";
  std::ofstream(p) << "run:\n  mode: vios\n";
  CHECK_THROWS_WITH(viso::load_system_config(p.string()), Catch::Contains("key 'run.mode'"));
  std::ofstream(p) << "msckf:\n  max_clone: 3\n";
  CHECK_THROWS_WITH(viso::load_system_config(p.string()), Catch::Contains("unknown key 'msckf.max_clone'"));
  // A mode set in code (viso bench once passed "vio,sio" through) is refused before any output.
  viso::RunOptions o;
  o.sequence = (viso_test::process_temp_dir() / "no_such_sequence").string();
  o.out_dir = (viso_test::process_temp_dir() / "bad_mode_out").string();
  o.config.run.mode = "vio,sio";
  CHECK_THROWS_WITH(viso::run_sequence(o), Catch::Contains("mode must be viso, vio, sio or dr, got 'vio,sio'"));
  CHECK_FALSE(fs::exists(o.out_dir));
}

TEST_CASE("SIO with the depth sensor and the DVL on a narrow sonar, and dead reckoning",
          "[pipeline][dvl][integration]") {
  // A 60 x 20 deg sonar sees one wall and the floor at a time: SIO alone drifts along them like an
  // IMU (docs/measurements.md). The DVL's velocity and the depth hold it.
  const fs::path seq = process_dir() / "seq_dvl";
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 25.0;
  c.seed = 3;
  c.camera.enabled = false;
  c.sonar.fov_horizontal_deg = 60.0;
  c.sonar.fov_vertical_deg = 20.0;
  viso::sim::simulate_sequence(c, seq.string());
  auto run = [&](const std::string& mode, bool nav, const std::string& name) {
    viso::RunOptions o;
    o.sequence = seq.string();
    o.out_dir = (process_dir() / name).string();
    o.config.run.mode = mode;
    o.config.run.build_map = false;
    o.config.run.use_depth = o.config.run.use_dvl = nav;
    o.plots = false;
    viso::RunResult r = viso::run_sequence(o);  // before the report is read
    return std::make_pair(std::move(r), nlohmann::json::parse(std::ifstream(o.out_dir + "/report.json")));
  };
  const auto [sio, j_sio] = run("sio", false, "sio_narrow");
  const auto [nav, j_nav] = run("sio", true, "sio_narrow_nav");
  const auto [dr, j_dr] = run("dr", false, "dr_narrow");
  REQUIRE(sio.accuracy);
  REQUIRE(nav.accuracy);
  REQUIRE(dr.accuracy);
  const double path = nav.path_length_m;
  INFO("path " << path << " m; SIO " << sio.trans_rmse_se3_m << " m, with depth and DVL " << nav.trans_rmse_se3_m
               << " m, DR " << dr.accuracy->ate.trans.rmse << " m; DVL updates " << j_nav["counts"]["dvl_updates"]
               << " of " << j_nav["counts"]["dvl_pings"] << ", DR poses " << dr.poses);
  CHECK(j_nav["counts"]["dvl_updates"].get<long long>() > 250);  // 13-14 Hz after the start
  CHECK(j_nav["counts"]["dvl_gated"].get<long long>() < 5);
  CHECK(j_nav["counts"]["depth_updates"].get<long long>() > 900);
  CHECK(nav.trans_rmse_se3_m < 0.004 * path);
  CHECK(nav.trans_rmse_se3_m < sio.trans_rmse_se3_m);
  // Dead reckoning: one pose per ping, drifting with the heading (no compass), under 1 % here.
  CHECK(dr.poses > 250);
  CHECK(dr.accuracy->ate.trans.rmse < 0.01 * path);
  CHECK(j_dr["counts"]["sonar_updates"].get<long long>() == 0);
  CHECK(j_dr["counts"]["visual_updates"].get<long long>() == 0);
  // DR needs both sensors: a sequence without them is refused, naming what is missing.
  viso::RunOptions o;
  o.sequence = short_sequence();
  o.out_dir = (process_dir() / "dr_refused").string();
  o.config.run.mode = "dr";
  CHECK_THROWS_WITH(viso::run_sequence(o), Catch::Contains("mode dr") && Catch::Contains("depth0/sensor.yaml"));
}

TEST_CASE("dead reckoning from a moving start: the DVL vetoes the still window and starts the filter",
          "[pipeline][dvl][integration]") {
  const fs::path seq = process_dir() / "seq_dvl_moving";
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 20.0;
  c.seed = 5;
  c.camera.enabled = false;
  c.trajectory.pattern = "wall_survey";
  c.trajectory.still_s = 0.0;
  c.trajectory.ramp_s = 2.0;
  viso::sim::simulate_sequence(c, seq.string());
  viso::RunOptions o;
  o.sequence = seq.string();
  o.out_dir = (process_dir() / "dr_moving").string();
  o.config.run.mode = "dr";
  o.config.run.build_map = false;
  o.plots = false;
  const viso::RunResult r = viso::run_sequence(o);
  REQUIRE(r.accuracy);
  INFO(r.init_status << "; ATE " << r.accuracy->ate.trans.rmse << " m over " << r.path_length_m << " m");
  // The IMU alone takes the smooth speed-up for stillness at 1 s (accel std under its limit); the
  // DVL's 0.1-0.2 m/s refuses that window, and its start follows within the next window.
  CHECK(r.init_status.find("DVL start") != std::string::npos);
  CHECK(r.init_after_s < 2.5);
  CHECK(r.accuracy->ate.trans.rmse < 0.01 * r.path_length_m);
}

TEST_CASE("VIO with the depth sensor: viso run --sensors depth reads depth0 and is at least as good",
          "[pipeline][depth][integration]") {
  const fs::path seq = process_dir() / "seq_depth";
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 12.0;
  c.seed = 12;
  c.depth.enabled = true;
  c.trajectory.pitch_amp_deg = 12.0;
  viso::sim::simulate_sequence(c, seq.string());
  const viso::RunResult vio = run_on(seq.string(), "vio", false, "vio_no_depth");
  viso::RunOptions o;
  o.sequence = seq.string();
  o.out_dir = (process_dir() / "vio_depth").string();
  o.config.run.mode = "vio";
  o.config.run.build_map = false;
  o.config.run.use_depth = true;
  o.plots = false;
  const viso::RunResult with = viso::run_sequence(o);
  REQUIRE(vio.accuracy);
  REQUIRE(with.accuracy);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(o.out_dir + "/report.json"));
  INFO("VIO " << vio.accuracy->ate.trans.rmse << " m, with depth " << with.accuracy->ate.trans.rmse << " m; "
              << j["counts"]["depth_updates"] << " depth updates of " << j["counts"]["depth_samples"]);
  CHECK(j["counts"]["depth_samples"].get<long long>() >= 590);  // of 600: the run ends with the last image
  CHECK(j["counts"]["depth_updates"].get<long long>() > 450);   // the samples after initialisation
  CHECK(j["counts"]["depth_gated"].get<long long>() < 10);
  CHECK(with.accuracy->ate.trans.rmse <= vio.accuracy->ate.trans.rmse * 1.1 + 0.001);
  // Asked for a depth sensor the sequence does not have: refused, naming it.
  o.sequence = short_sequence();
  CHECK_THROWS_WITH(viso::run_sequence(o), Catch::Contains("depth0/sensor.yaml"));
}
