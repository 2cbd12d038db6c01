#pragma once
// ROS 1 bag -> EuRoC sequence folder (docs/data_formats.md), so that a recording made with ROS runs like any
// other sequence: `viso import-bag REC.bag --out SEQ --calib CALIB; viso run SEQ`.
//
// Messages: sensor_msgs/Imu (imu0/data.csv), sensor_msgs/Image or sensor_msgs/CompressedImage
// (cam0, cam1: PNG; mono8, mono16 (scaled to 8 bit), bgr8, rgb8, bgra8, rgba8; jpeg or png
// compressed), sensor_msgs/PointCloud2 (sonar0: PCD with x y z intensity, in the cloud's frame,
// which must be the sonar's), sensor_msgs/FluidPressure (depth0/data.csv, pressure in Pa; the
// message has no temperature, written as 0), geometry_msgs/TwistWithCovarianceStamped (dvl0: a
// DVL's velocity in its own frame, as velocity-only pings). Times are the messages' header stamps (the sensor's clock),
// or the bag's receive times with use_bag_time (then also where a header stamp is zero).
//
// Stereo: cam0 and cam1 images are paired by stamp (within max_pair_offset_s); a pair takes cam0's
// stamp for both files, as EuRoC lists one stamp per pair. Unpaired images, messages out of time
// order per topic, non-finite IMU samples and unsupported encodings are skipped and counted, with
// the first few named by topic and message index in the warnings.
//
// Calibration is not in a bag: calib_dir (a EuRoC folder, or its mav0, holding <sensor>/sensor.yaml)
// gives the sensor.yaml files, copied unchanged; or it holds Kalibr's outputs (a
// *camchain-imucam*.yaml, and imu.yaml: viso/io/kalibr.h), from which cam0, cam1 and imu0's are
// written. Without it the result lists the files still missing.
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace viso {

struct BagImportOptions {
  std::string bag_path;
  std::string out_dir;
  std::string calib_dir;  // optional
  // Topics; empty: found by message type (the one Imu topic; two image topics: the one whose name
  // holds "left", "cam0" or sorts first is cam0; the one PointCloud2 topic is the sonar).
  std::string imu_topic, cam0_topic, cam1_topic, sonar_topic;
  std::string depth_topic;  // FluidPressure (empty: the one such topic, if any)
  std::string dvl_topic;    // TwistWithCovarianceStamped (empty: the one such topic, if any)
  // A driver that publishes the gyroscope and the accelerometer on two topics (RealSense): both
  // named, or found when they are the bag's only two Imu topics; merged onto the faster one's
  // stamps, the other interpolated.
  std::string imu_gyro_topic, imu_accel_topic;
  bool use_bag_time = false;
  double max_pair_offset_s = 0.005;
  int png_compression = 1;
};

struct BagTopicCount {
  std::string sensor;  // imu0 | cam0 | cam1 | sonar0 | depth0 | dvl0
  std::string topic, type;
  long long messages = 0, written = 0, skipped = 0;
};

struct BagImportResult {
  std::vector<BagTopicCount> topics;
  long long stereo_pairs = 0;
  std::vector<std::string> warnings;             // skipped data (the first 20 named), missing calibration
  std::vector<std::string> notes;                // how the IMU was assembled (a merge's rates and counts)
  std::vector<std::string> missing_sensor_yaml;  // mav0/<sensor>/sensor.yaml still to provide
};

// The topics a bag's sensors come from: named in the options (checked against the bag), else found
// by type as import_bag documents. types: topic -> ROS type. InputError as import_bag's.
struct BagTopicChoice {
  std::string imu, cam0, cam1, sonar, depth, dvl;  // empty: none
  // Two Imu topics to merge (imu is then empty): named as gyroscope and accelerometer, or the
  // bag's only two, their roles to be found from their messages (which fields are present).
  std::string imu_a, imu_b;
  bool imu_roles_known = false;  // imu_a is the gyroscope's, imu_b the accelerometer's
};
BagTopicChoice choose_bag_topics(const std::string& bag_path, const std::map<std::string, std::string>& types,
                                 const BagImportOptions& options);

// progress(fraction done, messages read). Throws InputError naming the bag for a file that is not
// a readable bag, a named topic that is absent or has another type, and when nothing was found.
BagImportResult import_bag(const BagImportOptions& options,
                           const std::function<void(double, long long)>& progress = {});

// False when this build has no ROS bag support (the libraries were not found at configure time).
bool bag_import_available();

}  // namespace viso
