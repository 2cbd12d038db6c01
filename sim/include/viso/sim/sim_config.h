#pragma once
// Simulator parameters: plain structs with in-class defaults and a visit() listing each field
// once (config.h). Presets (presets.h) start from these defaults; a YAML file overrides any key.
// Vectors of 3 are (x, y, z) in the frame named by the key, or (r, g, b) per colour channel.
#include <cstdint>
#include <string>
#include <vector>

namespace viso::sim {

struct WorldParams {
  std::string kind = "tank";     // tank | lake
  double tank_size_m = 12.0;     // square tank side (x and y)
  double tank_depth_m = 2.85;    // water depth; floor at z = 0, surface at z = tank_depth_m
  double lake_extent_m = 60.0;   // square lake patch side
  double lake_depth_m = 8.0;     // mean water depth; mean bottom at z = 0
  double lake_relief_m = 2.5;    // peak-to-peak bottom relief (fbm)
  int lake_rocks = 40;           // ellipsoidal rocks on the bottom
  double texel_m = 0.005;        // size of one texel of the detail textures
  int world_seed = 7;            // geometry and textures (independent of the sensor seed)
  double mesh_spacing_m = 0.05;  // vertex spacing of world/mesh.ply
  template <class V>
  void visit(V& v) {
    v("kind", kind, "tank | lake");
    v("tank_size_m", tank_size_m, "tank side length, m");
    v("tank_depth_m", tank_depth_m, "tank water depth, m");
    v("lake_extent_m", lake_extent_m, "lake patch side, m");
    v("lake_depth_m", lake_depth_m, "lake mean depth, m");
    v("lake_relief_m", lake_relief_m, "lake bottom relief peak-to-peak, m");
    v("lake_rocks", lake_rocks, "number of rocks on the lake bottom");
    v("texel_m", texel_m, "detail texture resolution, m per texel");
    v("world_seed", world_seed, "seed of geometry and textures");
    v("mesh_spacing_m", mesh_spacing_m, "vertex spacing of world/mesh.ply, m");
  }
};

struct TrajectoryParams {
  std::string pattern = "loop";                    // loop | figure8 | lawnmower | wall_survey | tum
  std::string tum_file;                            // for pattern tum: positions and attitude splined
  double still_s = 3.0;                            // standing still at the start (>= 2 s for initialisation)
  double ramp_s = 3.0;                             // smooth speed-up after standing still
  std::vector<double> center_m = {0.0, 0.0, 1.3};  // pattern centre in W
  double size_x_m = 3.2;                           // half extent along x (loop radius, sweep half-width)
  double size_y_m = 2.8;                           // half extent along y (loop radius, lawnmower leg spacing)
  double period_s = 70.0;                          // one lap / one sweep pair
  double depth_amp_m = 0.25;                       // vertical oscillation amplitude
  double roll_amp_deg = 3.0;
  double pitch_amp_deg = 2.5;
  double yaw_amp_deg = 6.0;  // yaw wobble on top of the heading
  template <class V>
  void visit(V& v) {
    v("pattern", pattern, "loop | figure8 | lawnmower | wall_survey | tum");
    v("tum_file", tum_file, "TUM trajectory for pattern tum");
    v("still_s", still_s, "standing still at the start, s");
    v("ramp_s", ramp_s, "speed-up time after standing still, s");
    v("center_m", center_m, "pattern centre in the world frame, m");
    v("size_x_m", size_x_m, "half extent along x, m");
    v("size_y_m", size_y_m, "half extent along y (lawnmower: leg spacing), m");
    v("period_s", period_s, "lap or sweep period, s");
    v("depth_amp_m", depth_amp_m, "vertical oscillation amplitude, m");
    v("roll_amp_deg", roll_amp_deg, "roll oscillation amplitude, deg");
    v("pitch_amp_deg", pitch_amp_deg, "pitch oscillation amplitude, deg");
    v("yaw_amp_deg", yaw_amp_deg, "yaw wobble amplitude, deg");
  }
};

struct ImuParams {
  double rate_hz = 200.0;
  double gyro_noise_density = 1.6968e-04;                          // rad / s / sqrt(Hz)
  double gyro_random_walk = 1.9393e-05;                            // rad / s^2 / sqrt(Hz)
  double accel_noise_density = 2.0000e-3;                          // m / s^2 / sqrt(Hz)
  double accel_random_walk = 3.0000e-3;                            // m / s^3 / sqrt(Hz)
  std::vector<double> gyro_bias_init = {0.0021, -0.0013, 0.0017};  // rad/s
  std::vector<double> accel_bias_init = {0.045, -0.031, 0.052};    // m/s^2
  bool noise_free = false;                                         // no white noise, constant biases (tests)
  // Vibration of the IMU's mount (rotors, thrusters, a pump): per axis k a tone of amplitude
  // vibration_accel_mps2[k] (and vibration_gyro_radps[k]) at vibration_hz * (0.92, 1, 1.08)[k],
  // zero mean; added to the measurements, not to the truth (the mount's 0.1 mm oscillation at
  // 18 Hz is not the vehicle's motion). Zero amplitudes: none.
  std::vector<double> vibration_accel_mps2 = {0.0, 0.0, 0.0};
  std::vector<double> vibration_gyro_radps = {0.0, 0.0, 0.0};
  double vibration_hz = 18.0;
  template <class V>
  void visit(V& v) {
    v("rate_hz", rate_hz, "IMU rate, Hz");
    v("gyro_noise_density", gyro_noise_density, "rad/s/sqrt(Hz)");
    v("gyro_random_walk", gyro_random_walk, "rad/s^2/sqrt(Hz)");
    v("accel_noise_density", accel_noise_density, "m/s^2/sqrt(Hz)");
    v("accel_random_walk", accel_random_walk, "m/s^3/sqrt(Hz)");
    v("gyro_bias_init", gyro_bias_init, "initial gyroscope bias, rad/s");
    v("accel_bias_init", accel_bias_init, "initial accelerometer bias, m/s^2");
    v("noise_free", noise_free, "no white noise and constant biases");
    v("vibration_accel_mps2", vibration_accel_mps2, "mount vibration: accel tone amplitude per axis, m/s^2 (0: none)");
    v("vibration_gyro_radps", vibration_gyro_radps, "mount vibration: gyro tone amplitude per axis, rad/s");
    v("vibration_hz", vibration_hz, "mount vibration frequency (the axes at 0.92, 1 and 1.08 times it), Hz");
  }
};

struct CameraParams {
  bool enabled = true;
  double rate_hz = 20.0;
  double start_offset_s = 0.0125;  // first frame after the first IMU sample
  double time_offset_s = 0.0;      // t_imu = t_cam + offset (capture happens at t_cam + offset)
  int width = 752, height = 480;
  double fu = 420.0, fv = 420.0, cu = 376.0, cv = 240.0;            // px (about 83 x 60 deg)
  std::string distortion_model = "radial-tangential";               // or "equidistant" (a fisheye lens)
  std::vector<double> distortion = {-0.12, 0.02, 0.0004, -0.0003};  // k1 k2 p1 p2 [k3]; equidistant k1 k2 k3 k4
  double baseline_m = 0.12;
  std::vector<double> cam0_position_m = {0.22, 0.06, 0.05};  // in the body (x fwd, y left, z up)
  double tilt_down_deg = 20.0;                               // optical axis below the body's forward axis
  double pan_deg = 0.0;                                      // optical axis to the right of forward
  std::vector<double> cam1_rpy_err_deg = {0.15, -0.2, 0.1};  // cam1 misalignment vs cam0
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "render the stereo camera");
    v("rate_hz", rate_hz, "frame rate, Hz");
    v("start_offset_s", start_offset_s, "first frame time after the first IMU sample, s");
    v("time_offset_s", time_offset_s, "true offset t_imu = t_cam + offset, s");
    v("width", width, "px");
    v("height", height, "px");
    v("fu", fu, "px");
    v("fv", fv, "px");
    v("cu", cu, "px");
    v("cv", cv, "px");
    v("distortion_model", distortion_model, "lens model: radial-tangential or equidistant (Kannala-Brandt fisheye)");
    v("distortion", distortion, "radial-tangential k1 k2 p1 p2 [k3], or equidistant k1 k2 k3 k4");
    v("baseline_m", baseline_m, "stereo baseline along cam0's x, m");
    v("cam0_position_m", cam0_position_m, "cam0 centre in the body frame, m");
    v("tilt_down_deg", tilt_down_deg, "optical axis tilt below forward, deg");
    v("pan_deg", pan_deg, "optical axis pan to the right, deg");
    v("cam1_rpy_err_deg", cam1_rpy_err_deg, "cam1 rotation error vs cam0 (x, y, z), deg");
  }
};

// Underwater image formation per colour channel (r, g, b): attenuation, backscatter, ambient
// light from the surface, the vehicle's lamps, turbidity blur, pixel noise and blackouts.
struct WaterParams {
  std::vector<double> attenuation_per_m = {0.38, 0.085, 0.07};  // beta_c, 1/m
  std::vector<double> backscatter = {0.05, 0.24, 0.28};         // B_inf_c at the surface
  std::vector<double> ambient = {1.0, 1.0, 1.0};                // irradiance at the surface
  double ambient_level = 1.0;                                   // 0: no daylight (dark)
  double lamp_power = 0.0;                                      // vehicle lamps (irradiance at 1 m on axis)
  double lamp_cone_deg = 35.0;                                  // Gaussian half width of the lamp beam
  double lamp_backscatter = 0.05;                               // lamp light scattered back by the water
  double exposure = 1.6;
  double blur_sigma_px = 0.0;           // forward scattering (turbid)
  double noise_sigma = 1.5;             // read noise, 8-bit levels
  double shot_noise = 0.04;             // variance per level of signal
  std::vector<double> blackout_s = {};  // [t0, t1, t0, t1, ...] camera covered, s from start
  template <class V>
  void visit(V& v) {
    v("attenuation_per_m", attenuation_per_m, "attenuation coefficient per channel rgb, 1/m");
    v("backscatter", backscatter, "veiling light colour rgb (ambient-lit water)");
    v("ambient", ambient, "surface irradiance colour rgb");
    v("ambient_level", ambient_level, "daylight scale (0 = dark)");
    v("lamp_power", lamp_power, "vehicle lamp irradiance at 1 m on axis");
    v("lamp_cone_deg", lamp_cone_deg, "lamp beam half width, deg");
    v("lamp_backscatter", lamp_backscatter, "lamp light scattered back into the camera");
    v("exposure", exposure, "linear gain before gamma");
    v("blur_sigma_px", blur_sigma_px, "forward-scatter blur sigma, px");
    v("noise_sigma", noise_sigma, "pixel read noise, 8-bit levels");
    v("shot_noise", shot_noise, "shot noise variance per 8-bit level");
    v("blackout_s", blackout_s, "blackout intervals [t0, t1, ...] from start, s");
  }
};

struct SonarParams {
  bool enabled = true;
  double rate_hz = 5.0;
  double start_offset_s = 0.0371;
  double time_offset_s = 0.0;  // t_imu = t_sonar + offset
  int width = 256, height = 64;
  double fov_horizontal_deg = 90.0, fov_vertical_deg = 40.0;
  double range_min_m = 0.3, range_max_m = 15.0;
  std::vector<double> position_m = {0.28, -0.04, -0.08};  // in the body frame
  double tilt_down_deg = 14.0;
  double pan_deg = 8.0;
  double roll_deg = 4.0;
  double range_noise_m = 0.015;      // range noise sigma at 0 m
  double range_noise_per_m = 0.002;  // sigma growth per metre of range
  double beam_spread_deg = 0.8;      // sigma of the echo direction within the beam footprint
  double grazing_cutoff_deg = 78.0;  // no return above this incidence angle
  double grazing_soft_deg = 20.0;    // returns thin out over this band below the cutoff
  double dropout = 0.25;             // random missing returns
  double spurious = 0.004;           // beams with a spurious water-column echo
  double intensity_noise = 0.15;     // relative intensity noise
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "simulate the sonar");
    v("rate_hz", rate_hz, "ping rate, Hz");
    v("start_offset_s", start_offset_s, "first ping after the first IMU sample, s");
    v("time_offset_s", time_offset_s, "true offset t_imu = t_sonar + offset, s");
    v("width", width, "beams across");
    v("height", height, "beams up-down");
    v("fov_horizontal_deg", fov_horizontal_deg, "deg");
    v("fov_vertical_deg", fov_vertical_deg, "deg");
    v("range_min_m", range_min_m, "m");
    v("range_max_m", range_max_m, "m");
    v("position_m", position_m, "sonar origin in the body frame, m");
    v("tilt_down_deg", tilt_down_deg, "deg");
    v("pan_deg", pan_deg, "deg");
    v("roll_deg", roll_deg, "deg");
    v("range_noise_m", range_noise_m, "range noise sigma, m");
    v("range_noise_per_m", range_noise_per_m, "range noise sigma growth per metre");
    v("beam_spread_deg", beam_spread_deg, "echo direction spread within the beam, deg");
    v("grazing_cutoff_deg", grazing_cutoff_deg, "no return beyond this incidence, deg");
    v("grazing_soft_deg", grazing_soft_deg, "fade band below the cutoff, deg");
    v("dropout", dropout, "probability of a missing return");
    v("spurious", spurious, "probability of a water-column echo per beam");
    v("intensity_noise", intensity_noise, "relative intensity noise");
  }
};

// A pressure depth sensor (Blue Robotics Bar30 class; docs/data_formats.md, "Depth and DVL"):
// p = surface_pressure + rho_true g (z_surface - z_S) + N(0, noise_pa^2), rounded to
// resolution_pa, with z_S the sensor's world height and z_surface the world's water surface.
struct DepthSensorParams {
  bool enabled = true;
  double rate_hz = 50.0;
  double start_offset_s = 0.0113;                        // first sample after the first IMU sample, s
  std::vector<double> position_m = {-0.12, 0.10, 0.06};  // in the body frame
  double noise_pa = 20.0;                                // white-noise sigma (0.2 mbar)
  double resolution_pa = 20.0;                           // quantisation step (0: none)
  double fluid_density_kg_m3 = 997.0;                    // what depth0/sensor.yaml says
  double true_fluid_density_kg_m3 = 0.0;                 // the water's (0: as sensor.yaml says)
  double surface_pressure_pa = 101325.0;
  double temperature_degc = 12.0;
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "simulate the pressure depth sensor");
    v("rate_hz", rate_hz, "sample rate, Hz");
    v("start_offset_s", start_offset_s, "first sample after the first IMU sample, s");
    v("position_m", position_m, "sensor position in the body frame, m");
    v("noise_pa", noise_pa, "white-noise sigma, Pa");
    v("resolution_pa", resolution_pa, "quantisation step, Pa (0: none)");
    v("fluid_density_kg_m3", fluid_density_kg_m3, "density written to sensor.yaml, kg/m^3");
    v("true_fluid_density_kg_m3", true_fluid_density_kg_m3, "the water's density (0: as sensor.yaml), kg/m^3");
    v("surface_pressure_pa", surface_pressure_pa, "air pressure at the surface, Pa");
    v("temperature_degc", temperature_degc, "water temperature, degC");
  }
};

// A Doppler velocity log (Water Linked A50 class; docs/data_formats.md, "Depth and DVL"), facing
// down: four beams at beam_angle_deg from its z axis, each ray-cast against the world. A beam is
// invalid beyond range_max_m, under range_min_m, at more than grazing_cutoff_deg incidence, or by
// a random dropout; beam i measures (1 + scale_error) d_i . v_D + N(0, beam_sigma_m_s^2). Pings
// come every 1 / rate_hz + altitude * interval_per_altitude_s_m seconds, at least rate_min_hz.
struct DvlSensorSimParams {
  bool enabled = true;
  double rate_hz = 15.0;                                // at the lowest altitude
  double rate_min_hz = 4.0;                             // at the highest
  double interval_per_altitude_s_m = 0.004;             // ping interval growth per metre of altitude
  double start_offset_s = 0.0527;                       // first ping after the first IMU sample, s
  std::vector<double> position_m = {0.05, 0.0, -0.16};  // in the body frame
  // Its axes: x forward, y right, z down of the body, turned by mount_rpy_deg (written to
  // sensor.yaml) and then by misalignment_deg (the truth, which sensor.yaml does not know).
  std::vector<double> mount_rpy_deg = {0.0, 0.0, 0.0};
  std::vector<double> misalignment_deg = {0.2, -0.3, 0.8};
  double beam_angle_deg = 22.5;
  double beam_sigma_m_s = 0.01;
  double scale_error = 0.002;  // the true scale factor error of all beams (sensor.yaml states it)
  double range_min_m = 0.05, range_max_m = 50.0;
  double grazing_cutoff_deg = 80.0;
  double dropout = 0.01;  // random invalid beams
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "simulate the DVL");
    v("rate_hz", rate_hz, "ping rate at the lowest altitude, Hz");
    v("rate_min_hz", rate_min_hz, "least ping rate, Hz");
    v("interval_per_altitude_s_m", interval_per_altitude_s_m, "ping interval growth per metre of altitude, s/m");
    v("start_offset_s", start_offset_s, "first ping after the first IMU sample, s");
    v("position_m", position_m, "instrument position in the body frame, m");
    v("mount_rpy_deg", mount_rpy_deg, "mounting roll, pitch, yaw from facing down, x forward (in sensor.yaml), deg");
    v("misalignment_deg", misalignment_deg, "true roll, pitch, yaw error of the mounting (not in sensor.yaml), deg");
    v("beam_angle_deg", beam_angle_deg, "beam angle from the instrument's axis, deg");
    v("beam_sigma_m_s", beam_sigma_m_s, "white noise per beam, m/s");
    v("scale_error", scale_error, "true scale factor error of all beams");
    v("range_min_m", range_min_m, "least beam range, m");
    v("range_max_m", range_max_m, "greatest beam range, m");
    v("grazing_cutoff_deg", grazing_cutoff_deg, "no bottom lock above this incidence, deg");
    v("dropout", dropout, "probability of a random invalid beam");
  }
};

struct SimConfig {
  double duration_s = 60.0;
  std::int64_t seed = 1;                             // sensor noise
  std::int64_t start_time_ns = 1700000000000000000;  // epoch of the first IMU sample
  int threads = 2;                                   // render threads
  WorldParams world;
  TrajectoryParams trajectory;
  ImuParams imu;
  CameraParams camera;
  WaterParams water;
  SonarParams sonar;
  DepthSensorParams depth;
  DvlSensorSimParams dvl;
  template <class V>
  void visit(V& v) {
    v("duration_s", duration_s, "sequence length, s");
    v("seed", seed, "sensor noise seed");
    v("start_time_ns", start_time_ns, "timestamp of the first IMU sample, ns");
    v("threads", threads, "render threads");
    v.section("world", world);
    v.section("trajectory", trajectory);
    v.section("imu", imu);
    v.section("camera", camera);
    v.section("water", water);
    v.section("sonar", sonar);
    v.section("depth", depth);
    v.section("dvl", dvl);
  }
};

// Throws std::invalid_argument naming the key for values that cannot be simulated.
void validate(const SimConfig& c);

}  // namespace viso::sim
