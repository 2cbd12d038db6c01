#pragma once
// Sensor messages: what flows through System::feed. Frames per docs/architecture.md.
#include <Eigen/Core>
#include <array>
#include <opencv2/core/mat.hpp>
#include <string>
#include <variant>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/geometry.h"
#include "viso/core/time.h"

namespace viso {

// One IMU sample in the IMU (= body) frame I. a_m = R_WI^T (a_W - g_W) + b_a + n_a.
struct ImuSample {
  TimeNs t_ns = 0;
  Vec3 gyro_radps = Vec3::Zero();  // w_m, rad/s
  Vec3 accel_mps2 = Vec3::Zero();  // a_m, specific force, m/s^2
};

// A synchronised stereo pair. Images are 8-bit, 1 (grey) or 3 (BGR) channels; either may be
// empty when the file was missing (the reader then says so and skips the frame instead).
struct StereoFrame {
  TimeNs t_ns = 0;        // left camera timestamp
  TimeNs t_right_ns = 0;  // right camera timestamp (equal to t_ns for a hardware-synced rig)
  cv::Mat left;           // cam0
  cv::Mat right;          // cam1
  // Grey copies of colour images (bgr_to_grey), made where the images are decoded when a colour
  // consumer (the map) needs left and right as they are: the front-end then takes these instead of
  // converting, as a camera driver delivers mono and colour streams. Empty otherwise.
  cv::Mat left_grey, right_grey;
  std::string left_path;  // source files, for messages
  std::string right_path;
};

// The grey image of an 8-bit BGR (3 channels) or BGRA (4) image, by cv::cvtColor. The one
// conversion of the system: the reader (grey reads) and the front-end (colour frames) both use
// it, so the estimate does not depend on where the conversion ran. out must not share in's pixels.
void bgr_to_grey(const cv::Mat& in, cv::Mat* out);

// One sonar scan: valid returns only, in the sonar frame So (x forward, y right, z down).
struct SonarScan {
  TimeNs t_ns = 0;  // ping time
  std::vector<Eigen::Vector3f> points_So_m;
  std::vector<float> intensity;  // same length as points_So_m (0 when the source has none)
  std::string source;            // file (and packet) it came from
};

// One absolute pressure reading (docs/data_formats.md, "Depth and DVL": depth0).
struct PressureSample {
  TimeNs t_ns = 0;
  double pressure_pa = 0.0;  // absolute
  double temperature_degc = 0.0;
};

// One DVL ping (docs/data_formats.md, "Depth and DVL": dvl0), in the instrument frame D (x
// forward, y right, z down). Beam i's direction is d_i = (sin a cos phi_i, sin a sin phi_i, cos a)
// with a = beam_angle_deg and phi_i = 45 + 90 i deg; it measures v_i = d_i . v_D.
struct DvlBeam {
  double velocity_mps = 0.0;  // along the beam
  double distance_m = 0.0;    // range to the bottom along the beam
  bool valid = false;
};
// Beam i's unit direction in D (i = 0..3).
Vec3 dvl_beam_direction_D(int beam, double beam_angle_deg);

struct DvlSample {
  TimeNs t_ns = 0;                 // time of validity (the middle of the ping)
  Vec3 v_D_mps = Vec3::Zero();     // least squares over the valid beams
  double fom_mps = 0.0;            // the instrument's figure of merit (a velocity sigma)
  double altitude_m = 0.0;         // vertical distance to the bottom
  bool valid = false;              // at least 3 valid beams
  std::array<DvlBeam, 4> beams{};  // all invalid when the source gives only v_D (a ROS twist)
  bool has_beams = false;
};

// Ground-truth state of the body (IMU) frame in the world frame W (EuRoC ground-truth row).
struct GroundTruthState {
  TimeNs t_ns = 0;
  Pose T_WI;
  Vec3 v_IinW_mps = Vec3::Zero();
  Vec3 bias_gyro_radps = Vec3::Zero();
  Vec3 bias_accel_mps2 = Vec3::Zero();
};

using Measurement = std::variant<ImuSample, StereoFrame, SonarScan, PressureSample, DvlSample>;

// Why an image cannot go to the stereo front-end of camera `cam`, or "": it must be 8-bit grey,
// BGR or BGRA at the calibrated resolution. The reader skips such a frame; the front-end refuses it.
std::string image_format_problem(const cv::Mat& img, const CameraIntrinsics& cam);

inline TimeNs timestamp_of(const Measurement& m) {
  return std::visit([](const auto& x) { return x.t_ns; }, m);
}

}  // namespace viso
