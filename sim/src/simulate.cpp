#include "viso/sim/simulate.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>

#include "viso/io/config.h"
#include "viso/io/dataset.h"
#include "viso/io/sensor_yaml.h"
#include "viso/sim/camera_sim.h"
#include "viso/sim/dvl_sim.h"
#include "viso/sim/imu_sim.h"
#include "viso/sim/noise_table.h"
#include "viso/sim/pressure_sim.h"
#include "viso/sim/rig.h"
#include "viso/sim/sonar_sim.h"
#include "viso/sim/trajectory.h"

namespace viso::sim {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool in_blackout(const std::vector<double>& iv, double t) {
  for (size_t i = 0; i + 1 < iv.size(); i += 2)
    if (t >= iv[i] && t < iv[i + 1]) return true;
  return false;
}

std::string vec_yaml(const std::vector<double>& v) {
  std::ostringstream o;
  o.precision(10);
  o << '[';
  for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  o << ']';
  return o.str();
}

}  // namespace

void validate(const SimConfig& c) {
  auto need = [](bool ok, const std::string& msg) {
    if (!ok) throw std::invalid_argument(msg);
  };
  need(c.duration_s > 0 && c.duration_s < 7200, "duration_s must be in (0, 7200)");
  need(c.trajectory.still_s >= 0 && c.trajectory.ramp_s > 0, "trajectory: still_s >= 0 and ramp_s > 0");
  need(c.trajectory.period_s > 1, "trajectory.period_s must be > 1 s");
  need(c.imu.rate_hz > 0 && c.camera.rate_hz > 0 && c.sonar.rate_hz > 0 && c.depth.rate_hz > 0,
       "sensor rates must be positive");
  need(c.depth.position_m.size() == 3, "depth.position_m must hold 3 numbers");
  need(c.dvl.position_m.size() == 3 && c.dvl.mount_rpy_deg.size() == 3 && c.dvl.misalignment_deg.size() == 3,
       "dvl.position_m, dvl.mount_rpy_deg and dvl.misalignment_deg must hold 3 numbers");
  need(c.dvl.rate_hz > 0 && c.dvl.rate_min_hz > 0 && c.dvl.rate_min_hz <= c.dvl.rate_hz,
       "dvl: rates must be positive with rate_min_hz <= rate_hz");
  need(c.dvl.beam_angle_deg > 0 && c.dvl.beam_angle_deg < 60 && c.dvl.beam_sigma_m_s > 0,
       "dvl: beam_angle_deg in (0, 60) and beam_sigma_m_s > 0");
  need(c.camera.width > 0 && c.camera.height > 0 && c.camera.fu > 0 && c.camera.fv > 0, "camera: bad intrinsics");
  need(c.water.blackout_s.size() % 2 == 0, "water.blackout_s: needs pairs [t0, t1]");
  need(c.world.mesh_spacing_m > 0.005, "world.mesh_spacing_m must be > 0.005");
  need(c.threads >= 1 && c.threads <= 64, "threads must be in [1, 64]");
}

std::string truth_yaml(const SimConfig& c) {
  const SimRig rig = make_rig(c);
  std::ostringstream o;
  o.precision(17);
  o << "# Ground truth of the simulated rig (body = imu0: x forward, y left, z up).\n";
  o << "cam0:\n  T_BS:\n"
    << matrix4_yaml(rig.T_BC0.matrix(), 4) << "  time_offset_s: " << c.camera.time_offset_s << "\n";
  o << "cam1:\n  T_BS:\n"
    << matrix4_yaml(rig.T_BC1.matrix(), 4) << "  time_offset_s: " << c.camera.time_offset_s << "\n";
  o << "sonar0:\n  T_BS:\n"
    << matrix4_yaml(rig.T_BSo.matrix(), 4) << "  time_offset_s: " << c.sonar.time_offset_s << "\n";
  o << "T_C0So:\n" << matrix4_yaml(rig.T_C0So().matrix(), 2);
  o << "water_surface_z_m: " << water_surface_z_m(c.world) << "\n";
  if (c.depth.enabled) {
    const double rho =
        c.depth.true_fluid_density_kg_m3 > 0 ? c.depth.true_fluid_density_kg_m3 : c.depth.fluid_density_kg_m3;
    o << "depth0:\n  T_BS:\n"
      << matrix4_yaml(depth_sensor_info(c.depth).T_BS.matrix(), 4) << "  noise_pa: " << c.depth.noise_pa
      << "\n  resolution_pa: " << c.depth.resolution_pa << "\n  fluid_density_kg_m3: " << rho << "\n";
  }
  if (c.dvl.enabled) {
    o << "dvl0:\n  T_BS:\n"
      << matrix4_yaml(dvl_T_BD(c.dvl, true).matrix(), 4) << "  beam_sigma_m_s: " << c.dvl.beam_sigma_m_s
      << "\n  scale_error: " << c.dvl.scale_error << "\n";
  }
  o << "imu0:\n";
  o << "  rate_hz: " << c.imu.rate_hz << "\n";
  o << "  gyroscope_noise_density: " << c.imu.gyro_noise_density << "\n";
  o << "  gyroscope_random_walk: " << c.imu.gyro_random_walk << "\n";
  o << "  accelerometer_noise_density: " << c.imu.accel_noise_density << "\n";
  o << "  accelerometer_random_walk: " << c.imu.accel_random_walk << "\n";
  o << "  gyroscope_bias_initial: " << vec_yaml(c.imu.gyro_bias_init) << "\n";
  o << "  accelerometer_bias_initial: " << vec_yaml(c.imu.accel_bias_init) << "\n";
  o << "  noise_free: " << (c.imu.noise_free ? "true" : "false") << "\n";
  o << "  gravity_W: [0, 0, -9.81]\n";
  const SonarParams& s = c.sonar;
  o << "sonar_noise:\n";
  o << "  range_noise_m: " << s.range_noise_m << "\n  range_noise_per_m: " << s.range_noise_per_m << "\n";
  o << "  beam_spread_deg: " << s.beam_spread_deg << "\n  grazing_cutoff_deg: " << s.grazing_cutoff_deg << "\n";
  o << "  dropout: " << s.dropout << "\n  spurious: " << s.spurious << "\n";
  o << "world: " << c.world.kind << "\n";
  o << "blackout_s: " << vec_yaml(c.water.blackout_s) << "\n";
  return o.str();
}

SimSummary simulate_sequence(const SimConfig& c, const std::string& out_dir, const ProgressFn& progress) {
  validate(c);
  const auto t_start = Clock::now();
  auto report = [&](double f, const char* stage) {
    if (progress) progress(f, stage);
  };
  SimSummary sum;
  World world = build_world(c.world);
  const SimRig rig = make_rig(c);
  const Trajectory traj(c.trajectory, c.duration_s);
  const std::uint64_t seed = static_cast<std::uint64_t>(c.seed);

  DatasetWriter w(out_dir);
  const RigCalibration sensors = rig_calibration(c, rig);
  w.write_sensor(sensors.imu0);
  if (sensors.cam0) w.write_sensor(*sensors.cam0);
  if (sensors.cam1) w.write_sensor(*sensors.cam1);
  if (sensors.sonar0) w.write_sensor(*sensors.sonar0);
  if (c.depth.enabled) w.write_sensor(depth_sensor_info(c.depth));
  if (c.dvl.enabled) w.write_sensor(dvl_sensor_info(c.dvl));

  const std::filesystem::path wdir = std::filesystem::path(out_dir) / "world";
  std::filesystem::create_directories(wdir);
  const ColorMesh mesh = world.mesh(c.world.mesh_spacing_m);
  write_ply((wdir / "mesh.ply").string(), mesh);
  sum.mesh_vertices = static_cast<long long>(mesh.p_W.size());
  sum.mesh_triangles = static_cast<long long>(mesh.tri.size());
  {
    std::ofstream t((wdir / "truth.yaml").string());
    t << truth_yaml(c);
    std::ofstream cfg((wdir / "sim_config.yaml").string());
    cfg << "# Every simulator parameter of this sequence (viso sim --config accepts this file).\n"
        << config::dump_yaml(c);
    if (!t || !cfg) throw InputError(wdir.string() + ": cannot write truth.yaml / sim_config.yaml");
  }
  sum.seconds_world = since(t_start);

  auto t0 = Clock::now();
  report(0.0, "imu");
  const ImuSequence imu_seq = simulate_imu(traj, c.imu, c.duration_s, c.start_time_ns, seed);
  for (const auto& s : imu_seq.samples) w.add_imu(s);
  for (const auto& g : imu_seq.truth) w.add_groundtruth(g);
  sum.imu_samples = static_cast<long long>(imu_seq.samples.size());
  // Clearance: distance from the vehicle straight down to the nearest surface.
  sum.min_clearance_m = 1e9;
  for (size_t i = 0; i < imu_seq.truth.size(); i += 20) {
    SurfaceHit h;
    if (world.ray_cast(imu_seq.truth[i].T_WI.p, -Vec3::UnitZ(), 100.0, &h))
      sum.min_clearance_m = std::min(sum.min_clearance_m, h.t);
  }
  sum.seconds_imu = since(t0);

  const long long n_cam =
      c.camera.enabled
          ? static_cast<long long>(std::floor((c.duration_s - c.camera.start_offset_s) * c.camera.rate_hz + 1e-9)) + 1
          : 0;
  const long long n_sonar =
      c.sonar.enabled
          ? static_cast<long long>(std::floor((c.duration_s - c.sonar.start_offset_s) * c.sonar.rate_hz + 1e-9)) + 1
          : 0;
  const double work_total = 4.0 * n_cam + n_sonar + 1.0;  // a stereo pair costs about 4 scans

  t0 = Clock::now();
  if (n_cam > 0) {
    const CameraRenderer renderer(world, rig.K, c.water);
    // Encoding and writing pair k (one thread, PNG in the dataset writer) overlaps rendering pair
    // k + 1; only one write is in flight, so the writer is never used from two threads at once.
    std::future<void> writing;
    for (long long k = 0; k < n_cam; ++k) {
      cv::Mat left, right;
      const double t_cam = c.camera.start_offset_s + static_cast<double>(k) / c.camera.rate_hz;
      const TimeNs stamp = c.start_time_ns + sec_to_ns(t_cam);
      const TrajectoryState st = traj.state(t_cam + c.camera.time_offset_s);  // capture time
      const bool dark = in_blackout(c.water.blackout_s, t_cam);
      const std::uint64_t ns = splitmix64(seed * 0x51ed27ULL + static_cast<std::uint64_t>(k));
      renderer.render(st.T_WI * rig.T_BC0, ns, dark, c.threads, &left);
      renderer.render(st.T_WI * rig.T_BC1, splitmix64(ns), dark, c.threads, &right);
      if (writing.valid()) writing.get();
      writing = std::async(std::launch::async,
                           [&w, stamp, l = std::move(left), r = std::move(right)] { w.add_stereo(stamp, l, r); });
      ++sum.stereo_frames;
      report(4.0 * (k + 1) / work_total, "camera");
    }
    if (writing.valid()) writing.get();
  }
  sum.seconds_camera = since(t0);

  t0 = Clock::now();
  if (n_sonar > 0) {
    const SonarSimulator sonar(world, c.sonar);
    for (long long k = 0; k < n_sonar; ++k) {
      const double t_son = c.sonar.start_offset_s + static_cast<double>(k) / c.sonar.rate_hz;
      const TimeNs stamp = c.start_time_ns + sec_to_ns(t_son);
      const TrajectoryState st = traj.state(t_son + c.sonar.time_offset_s);
      const SonarScan scan = sonar.scan(st.T_WI * rig.T_BSo, stamp, splitmix64(seed * 0x7f4a7cULL + k));
      sum.sonar_points += static_cast<long long>(scan.points_So_m.size());
      w.add_sonar(scan);
      ++sum.sonar_scans;
      report((4.0 * n_cam + k + 1) / work_total, "sonar");
    }
  }
  sum.seconds_sonar = since(t0);
  if (c.depth.enabled)
    for (const PressureSample& s : simulate_pressure(traj, c.depth, water_surface_z_m(c.world), c.duration_s,
                                                     c.start_time_ns, splitmix64(seed * 0x9e3779b9ULL + 17)))
      w.add_pressure(s);
  if (c.dvl.enabled)
    for (const DvlSample& s :
         simulate_dvl(traj, world, c.dvl, c.duration_s, c.start_time_ns, splitmix64(seed * 0x9e3779b9ULL + 29)))
      w.add_dvl(s);
  w.close();
  sum.seconds_total = since(t_start);
  report(1.0, "done");
  return sum;
}

}  // namespace viso::sim
