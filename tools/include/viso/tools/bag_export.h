#pragma once
// Sequence folder -> ROS 1 bag (`viso export-bag SEQ --out REC.bag`), so that this project's
// simulator, or a recording, plays into a ROS stack: the standard message types, stamped with
// the sensor times (header and bag time alike).
//   /imu0            sensor_msgs/Imu (orientation marked absent: orientation_covariance[0] = -1)
//   /cam0/image_raw  sensor_msgs/Image, mono8 or bgr8 as the PNGs are; with compressed_images,
//   /cam1/image_raw  /camN/image_raw/compressed sensor_msgs/CompressedImage (PNG, lossless)
//   /sonar0/points   sensor_msgs/PointCloud2, x y z intensity float32, in the sonar's frame
//   /depth0/pressure sensor_msgs/FluidPressure, absolute Pa, its variance from sensor.yaml's noise_pa
//   /dvl0/twist      geometry_msgs/TwistWithCovarianceStamped, the DVL's v_D (its beams are not in
//                    a twist), sigma its fom (or beam_sigma_m_s); covariance[0] = -1 without bottom lock
// `viso import-bag` reads it back to the same sequence (images pixel for pixel, IMU and scans to
// the last written digit). Calibration stays in the folder's sensor.yaml files.
#include <functional>
#include <string>

namespace viso {

struct BagExportOptions {
  std::string seq_dir, bag_path;
  bool compressed_images = false;
  std::string compression = "none";  // chunk compression: none, bz2, lz4
};

struct BagExportResult {
  long long imu = 0, stereo_frames = 0, scans = 0, pressure = 0, dvl = 0;
};

// progress(fraction of the camera frames written). InputError for a folder that cannot be read,
// a bag that cannot be written, an unknown compression, or a build without ROS bag support.
BagExportResult export_bag(const BagExportOptions& options, const std::function<void(double)>& progress = {});

}  // namespace viso
