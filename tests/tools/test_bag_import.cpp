// viso import-bag: a ROS 1 bag written here with the real rosbag library (IMU, stereo images,
// a sonar point cloud, with the faults a recording has) converted and read back by the dataset
// reader: what was recorded comes back, what was broken is skipped and named.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../common/process_temp_dir.h"
#include "viso/io/csv.h"
#include "viso/io/dataset.h"
#include "viso/io/sensor_yaml.h"
#include "viso/tools/bag_import.h"

#ifdef VISO_HAVE_ROSBAG
#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>

namespace fs = std::filesystem;
using namespace viso;

namespace {

ros::Time ros_time(TimeNs t) {
  return ros::Time(static_cast<std::uint32_t>(t / 1000000000LL), static_cast<std::uint32_t>(t % 1000000000LL));
}

sensor_msgs::Image mono_image(TimeNs t, int k) {
  sensor_msgs::Image m;
  m.header.stamp = ros_time(t);
  m.height = 48;
  m.width = 64;
  m.encoding = "mono8";
  m.step = 64;
  m.data.resize(48 * 64);
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<std::uint8_t>((i * 7 + k * 13) % 251);
  return m;
}

// A colour camera's raw RGGB mosaic of one flat colour (B, G, R) = (30, 120, 210): R on even
// rows' even columns, B on odd rows' odd columns, G elsewhere.
sensor_msgs::Image bayer_image(TimeNs t) {
  sensor_msgs::Image m = mono_image(t, 0);
  m.encoding = "bayer_rggb8";
  for (std::uint32_t y = 0; y < m.height; ++y)
    for (std::uint32_t x = 0; x < m.width; ++x)
      m.data[y * m.step + x] = (y % 2 == 0 && x % 2 == 0) ? 210 : (y % 2 == 1 && x % 2 == 1) ? 30 : 120;
  return m;
}

// n points; every fourth one NaN (an organised cloud's missing return); intensity as uint8.
sensor_msgs::PointCloud2 cloud(TimeNs t, int n) {
  sensor_msgs::PointCloud2 m;
  m.header.stamp = ros_time(t);
  m.height = 1;
  m.width = static_cast<std::uint32_t>(n);
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    sensor_msgs::PointField f;
    f.name = names[k];
    f.offset = 4 * k;
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    m.fields.push_back(f);
  }
  sensor_msgs::PointField fi;
  fi.name = "intensity";
  fi.offset = 12;
  fi.datatype = sensor_msgs::PointField::UINT8;
  fi.count = 1;
  m.fields.push_back(fi);
  m.point_step = 16;
  m.row_step = 16 * m.width;
  m.data.assign(m.row_step, 0);
  for (int i = 0; i < n; ++i) {
    const float xyz[3] = {i % 4 == 3 ? NAN : 1.0f + 0.01f * i, 0.5f - 0.002f * i, -0.25f};
    std::memcpy(&m.data[16 * i], xyz, 12);
    m.data[16 * i + 12] = static_cast<std::uint8_t>(i % 200);
  }
  return m;
}

}  // namespace

TEST_CASE("import-bag: IMU, stereo and sonar from a ROS bag read back, faults skipped and named", "[tools][bag]") {
  const viso_test::ScopedTempDir tmp("bag_import");
  const std::string bag_path = tmp.dir + "/rec.bag";
  const TimeNs t0 = 1403636579758555392LL;  // a EuRoC-like stamp
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    for (int k = 0; k < 400; ++k) {
      const TimeNs t = t0 + 5000000LL * k;
      sensor_msgs::Imu m;
      m.header.stamp = ros_time(t);
      m.angular_velocity.x = 0.001 * k;
      m.angular_velocity.y = -0.5;
      m.angular_velocity.z = 0.25;
      m.linear_acceleration.x = 0.1;
      m.linear_acceleration.y = 0.0;
      m.linear_acceleration.z = 9.81 + 1e-4 * k;
      if (k == 100) m.linear_acceleration.y = NAN;  // a corrupt sample
      bag.write("/imu0", ros_time(t), m);
      if (k == 200) bag.write("/imu0", ros_time(t), m);  // the same stamp twice
    }
    for (int k = 0; k < 40; ++k) {
      const TimeNs t = t0 + 50000000LL * k + 2000000LL;
      sensor_msgs::Image l = mono_image(t, k), r = mono_image(t + 1000000LL, k + 1);  // cam1 1 ms later
      if (k == 10) l = bayer_image(t);                                                // a colour camera's mosaic
      if (k == 30) l.encoding = "yuv422";                                             // unsupported
      bag.write("/stereo/left/image_raw", ros_time(t), l);
      if (k != 20) bag.write("/stereo/right/image_raw", ros_time(t + 1000000LL), r);  // a dropped frame
    }
    for (int k = 0; k < 5; ++k) {
      const TimeNs t = t0 + 200000000LL * k + 37000000LL;
      bag.write("/sonar/points", ros_time(t), cloud(t, 100 + k));
    }
  }
  // Calibration: sensor.yaml files in a EuRoC-style folder.
  const std::string calib = tmp.dir + "/calib";
  for (const char* s : {"imu0", "cam0", "cam1", "sonar0"}) {
    SensorInfo info;
    info.name = s;
    info.sensor_type = std::string(s).rfind("cam", 0) == 0 ? "camera" : std::string(s) == "imu0" ? "imu" : "sonar3d";
    info.rate_hz = s[0] == 'i' ? 200.0 : s[0] == 'c' ? 20.0 : 5.0;
    if (info.sensor_type == "camera") {
      info.camera = CameraIntrinsics{};
      info.camera->width = 64;  // the bag's images
      info.camera->height = 48;
    }
    if (info.sensor_type == "imu") info.imu = ImuNoise{};
    if (info.sensor_type == "sonar3d") info.sonar = SonarGeometry{};
    fs::create_directories(fs::path(calib) / s);
    write_sensor_yaml((fs::path(calib) / s / "sensor.yaml").string(), info);
  }
  BagImportOptions o;
  o.bag_path = bag_path;
  o.out_dir = tmp.dir + "/seq";
  o.calib_dir = calib;
  double last_fraction = 0.0;
  const BagImportResult r = import_bag(o, [&](double f, long long) { last_fraction = f; });
  CHECK(last_fraction == Approx(1.0));
  REQUIRE(r.topics.size() == 4);
  // Topics found by type, left / right by name.
  CHECK(r.topics[0].topic == "/imu0");
  CHECK(r.topics[1].topic == "/stereo/left/image_raw");
  CHECK(r.topics[2].topic == "/stereo/right/image_raw");
  CHECK(r.topics[3].topic == "/sonar/points");
  CHECK(r.topics[0].messages == 401);
  CHECK(r.topics[0].written == 399);
  CHECK(r.topics[0].skipped == 2);
  // 40 left frames: frame 30's encoding is refused (its right frame is then alone), frame 20 has
  // no right frame: 38 pairs.
  CHECK(r.stereo_pairs == 38);
  CHECK(r.topics[1].skipped == 2);
  CHECK(r.topics[2].skipped == 1);
  CHECK(r.topics[3].written == 5);
  CHECK(r.missing_sensor_yaml.empty());
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(all);
  CHECK(all.find("/imu0 message 100: non-finite IMU sample, skipped") != std::string::npos);
  CHECK(all.find("/imu0 message 201: stamp") != std::string::npos);
  CHECK(all.find("/stereo/left/image_raw message 30: unsupported image encoding 'yuv422'") != std::string::npos);
  CHECK(all.find("resolution") == std::string::npos);  // the calibration is of these images
  CHECK(all.find("has no partner") != std::string::npos);

  // Read back through the dataset reader.
  std::vector<std::string> warnings;
  DatasetReader reader(o.out_dir, {}, [&](const Event& e) { warnings.push_back(e.detail); });
  CHECK(reader.rig().cam0.has_value());
  CHECK(reader.rig().sonar0.has_value());
  Measurement m;
  int imu = 0, frames = 0, scans = 0;
  TimeNs first_frame = 0;
  while (reader.next(&m)) {
    if (const auto* s = std::get_if<ImuSample>(&m)) {
      const int k = static_cast<int>((s->t_ns - t0) / 5000000LL);
      CHECK(s->t_ns == t0 + 5000000LL * k);
      CHECK(s->gyro_radps.x() == Approx(0.001 * k));
      CHECK(s->accel_mps2.z() == Approx(9.81 + 1e-4 * k));
      ++imu;
    } else if (const auto* f = std::get_if<StereoFrame>(&m)) {
      if (frames == 0) first_frame = f->t_ns;
      REQUIRE(f->left.rows == 48);
      REQUIRE(f->left.cols == 64);
      const int k = static_cast<int>((f->t_ns - t0 - 2000000LL) / 50000000LL);
      if (k == 10) {
        // The RGGB mosaic comes back demosaiced: the flat colour, in BGR order.
        REQUIRE(f->left.channels() == 3);
        const cv::Vec3b bgr = f->left.at<cv::Vec3b>(20, 31);
        CHECK(bgr[0] == 30);
        CHECK(bgr[1] == 120);
        CHECK(bgr[2] == 210);
        ++frames;
        continue;
      }
      // The mono8 image comes back pixel for pixel (as grey, or as three equal channels).
      const sensor_msgs::Image ref = mono_image(f->t_ns, k);
      cv::Mat l1;
      if (f->left.channels() == 3)
        cv::extractChannel(f->left, l1, 0);
      else
        l1 = f->left;
      REQUIRE(l1.isContinuous());
      CHECK(std::memcmp(l1.data, ref.data.data(), ref.data.size()) == 0);
      ++frames;
    } else if (const auto* sc = std::get_if<SonarScan>(&m)) {
      const int k = scans++;
      const int n = 100 + k;
      CHECK(static_cast<int>(sc->points_So_m.size()) == n - n / 4);  // NaN returns dropped
      CHECK(sc->points_So_m[1].x() == Approx(1.01f));
      CHECK(sc->intensity[2] == Approx(2.0f));
    }
  }
  CHECK(imu == 399);
  CHECK(frames == 38);
  CHECK(scans == 5);
  CHECK(first_frame == t0 + 2000000LL);

  // A calibration of another camera mode (752x480) than the bag's 64x48 images: said at import,
  // since `viso run` would skip every frame.
  for (const char* s : {"cam0", "cam1"}) {
    SensorInfo info = read_sensor_yaml((fs::path(calib) / s / "sensor.yaml").string(), s);
    info.camera->width = 752;
    info.camera->height = 480;
    write_sensor_yaml((fs::path(calib) / s / "sensor.yaml").string(), info);
  }
  o.out_dir = tmp.dir + "/seq_other_mode";
  const BagImportResult r2 = import_bag(o, {});
  std::string all2;
  for (const auto& w : r2.warnings) all2 += w + "\n";
  INFO(all2);
  CHECK(all2.find("cam0/sensor.yaml: resolution 752x480 but /stereo/left/image_raw's images are 64x48") !=
        std::string::npos);
  CHECK(all2.find("cam1/sensor.yaml: resolution 752x480 but /stereo/right/image_raw's images are 64x48") !=
        std::string::npos);
}

TEST_CASE("import-bag: a file that is not a bag, and a topic that is not in it, are errors naming them",
          "[tools][bag]") {
  const viso_test::ScopedTempDir tmp("bag_errors");
  const std::string junk = tmp.dir + "/junk.bag";
  std::ofstream(junk) << "not a bag\n";
  BagImportOptions o;
  o.bag_path = junk;
  o.out_dir = tmp.dir + "/seq";
  CHECK_THROWS_WITH(import_bag(o), Catch::Contains("junk.bag: not a readable ROS bag"));
  const std::string bag_path = tmp.dir + "/imu.bag";
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    sensor_msgs::Imu m;
    m.header.stamp = ros::Time(100, 0);
    m.angular_velocity.x = 0.01, m.linear_acceleration.z = 9.81;  // a real IMU is never zero throughout
    bag.write("/imu", m.header.stamp, m);
  }
  o.bag_path = bag_path;
  o.sonar_topic = "/sonar";
  CHECK_THROWS_WITH(import_bag(o), Catch::Contains("topic /sonar is not in the bag (topics: /imu (sensor_msgs/Imu))"));
  o.sonar_topic = "/imu";
  CHECK_THROWS_WITH(import_bag(o), Catch::Contains("topic /imu is sensor_msgs/Imu, not sensor_msgs/PointCloud2"));
  // Without a calibration folder the result says which sensor.yaml files are missing.
  o.sonar_topic.clear();
  const BagImportResult r = import_bag(o);
  REQUIRE(r.missing_sensor_yaml.size() == 1);
  CHECK(r.missing_sensor_yaml[0].find("imu0/sensor.yaml") != std::string::npos);
}

TEST_CASE("import-bag: the first 20 skipped messages are named, the rest counted", "[tools][bag]") {
  const viso_test::ScopedTempDir tmp("bag_many_skips");
  const std::string bag_path = tmp.dir + "/nan.bag";
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    for (int k = 0; k < 35; ++k) {
      sensor_msgs::Imu m;
      m.header.stamp = ros::Time(100, static_cast<std::uint32_t>(k * 5000000));
      m.linear_acceleration.z = k < 30 ? NAN : 9.81;
      m.angular_velocity.z = 0.001;
      bag.write("/imu", m.header.stamp, m);
    }
  }
  BagImportOptions o;
  o.bag_path = bag_path;
  o.out_dir = tmp.dir + "/seq";
  const BagImportResult r = import_bag(o);
  REQUIRE(r.topics.size() == 1);
  CHECK(r.topics[0].skipped == 30);
  CHECK(r.topics[0].written == 5);
  int named = 0;
  for (const auto& w : r.warnings) named += w.find("non-finite IMU sample") != std::string::npos ? 1 : 0;
  CHECK(named == 20);
  bool summary = false;
  for (const auto& w : r.warnings) summary = summary || w.find("10 more messages skipped") != std::string::npos;
  CHECK(summary);
}

#else

TEST_CASE("import-bag: without ROS bag support the command says what to install", "[tools][bag]") {
  CHECK_FALSE(viso::bag_import_available());
  viso::BagImportOptions o;
  o.bag_path = "x.bag";
  CHECK_THROWS_WITH(viso::import_bag(o), Catch::Contains("librosbag-storage-dev"));
}

#endif

#ifdef VISO_HAVE_ROSBAG
namespace {

// imu0/data.csv rows: the stamp and six numbers.
std::vector<std::pair<TimeNs, std::array<double, 6>>> read_imu_rows(const std::string& path) {
  std::vector<std::pair<TimeNs, std::array<double, 6>>> out;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream in(line);
    std::pair<TimeNs, std::array<double, 6>> r;
    in >> r.first;
    for (double& v : r.second) in >> v;
    out.push_back(r);
  }
  return out;
}

// An analytic motion's specific force, m/s^2, and its rate, rad/s.
Vec3 accel_at(double t) {
  return Vec3(0.5 * std::sin(M_PI * t), 0.3 * std::cos(0.6 * M_PI * t), 9.81 + 0.2 * std::sin(2.0 * M_PI * t));
}
Vec3 gyro_at(double t) { return Vec3(0.1 * std::sin(0.8 * M_PI * t), -0.05, 0.2 * std::cos(0.4 * M_PI * t)); }

// A RealSense driver's bag: gyroscope at 200 Hz and accelerometer at 63 Hz on two topics, each
// message marking the other field absent (covariance[0] = -1), with the given chunk compression.
void write_split_imu_bag(const std::string& path, rosbag::compression::CompressionType compression) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  bag.setCompression(compression);
  const TimeNs t0 = 1'600'000'000'000'000'000LL;
  auto stamp = [&](double t) { return ros_time(t0 + static_cast<TimeNs>(std::llround(t * 1e9))); };
  for (int k = 0; k < 800; ++k) {  // 4 s
    const double t = k / 200.0;
    sensor_msgs::Imu m;
    m.header.stamp = stamp(t);
    const Vec3 w = gyro_at(t);
    m.angular_velocity.x = w.x(), m.angular_velocity.y = w.y(), m.angular_velocity.z = w.z();
    m.linear_acceleration_covariance[0] = -1.0;
    m.orientation_covariance[0] = -1.0;
    bag.write("/camera/gyro/sample", m.header.stamp, m);
  }
  for (int k = 0; k < 252; ++k) {
    const double t = 0.003 + k / 63.0;
    sensor_msgs::Imu m;
    m.header.stamp = stamp(t);
    const Vec3 a = accel_at(t);
    m.linear_acceleration.x = a.x(), m.linear_acceleration.y = a.y(), m.linear_acceleration.z = a.z();
    m.angular_velocity_covariance[0] = -1.0;
    m.orientation_covariance[0] = -1.0;
    bag.write("/camera/accel/sample", m.header.stamp, m);
  }
}

}  // namespace

TEST_CASE("import-bag: a gyroscope and an accelerometer on two topics are merged, BZ2 and LZ4 chunks read",
          "[tools][bag]") {
  const viso_test::ScopedTempDir tmp("bag_split_imu");
  for (const auto& [compression, name] :
       {std::pair{rosbag::compression::BZ2, "bz2"}, std::pair{rosbag::compression::LZ4, "lz4"}}) {
    const std::string bag_path = tmp.dir + "/realsense_" + name + ".bag";
    write_split_imu_bag(bag_path, compression);
    BagImportOptions o;
    o.bag_path = bag_path;
    o.out_dir = tmp.dir + "/seq_" + name;
    const BagImportResult r = import_bag(o);  // found by content: the bag's only two Imu topics
    REQUIRE(r.notes.size() == 1);
    INFO(r.notes[0]);
    CHECK(r.notes[0].find("gyroscope /camera/gyro/sample (200.0 Hz) and accelerometer /camera/accel/sample "
                          "(63.0 Hz)") != std::string::npos);
    // Every gyroscope sample inside the accelerometer's span, the acceleration interpolated.
    const auto rows = read_imu_rows(o.out_dir + "/mav0/imu0/data.csv");
    CHECK(rows.size() >= 790);
    CHECK(rows.size() <= 800);
    double worst_a = 0.0, worst_w = 0.0;
    for (const auto& [stamp, v] : rows) {
      const double t = static_cast<double>(stamp - 1'600'000'000'000'000'000LL) * 1e-9;
      worst_w = std::max(worst_w, (Vec3(v[0], v[1], v[2]) - gyro_at(t)).cwiseAbs().maxCoeff());
      worst_a = std::max(worst_a, (Vec3(v[3], v[4], v[5]) - accel_at(t)).cwiseAbs().maxCoeff());
    }
    // Linear interpolation of A sin(w t) over h = 1/63 s errs by at most A w^2 h^2 / 8: 2.5e-4 m/s^2
    // for the largest term here (0.2 m/s^2 at 1 Hz).
    WARN(name << ": the merged acceleration is within " << worst_a << " m/s^2 of the analytic motion");
    CHECK(worst_w < 1e-12);
    CHECK(worst_a < 2.6e-4);
    CHECK(worst_a > 1e-6);  // it was interpolated, not copied
  }
  // One of them alone, named, is refused rather than written with zero accelerations.
  BagImportOptions o;
  o.bag_path = tmp.dir + "/realsense_lz4.bag";
  o.out_dir = tmp.dir + "/seq_gyro_only";
  o.imu_topic = "/camera/gyro/sample";
  CHECK_THROWS_WITH(import_bag(o), Catch::Contains("/camera/gyro/sample carries no linear acceleration") &&
                                       Catch::Contains("--imu-gyro and --imu-accel"));
  // Named as gyroscope and accelerometer the other way round: refused, saying which lacks what.
  o.imu_topic.clear();
  o.imu_gyro_topic = "/camera/accel/sample";
  o.imu_accel_topic = "/camera/gyro/sample";
  o.out_dir = tmp.dir + "/seq_swapped";
  CHECK_THROWS_WITH(import_bag(o), Catch::Contains("/camera/accel/sample carries no angular velocity"));
}
TEST_CASE("import-bag --calib takes a folder of Kalibr's files", "[tools][bag]") {
  const viso_test::ScopedTempDir tmp("bag_kalibr");
  const std::string bag_path = tmp.dir + "/imu.bag";
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    for (int k = 0; k < 10; ++k) {
      sensor_msgs::Imu m;
      m.header.stamp = ros::Time(100, static_cast<std::uint32_t>(k * 5000000));
      m.angular_velocity.x = 0.01, m.linear_acceleration.z = 9.81;
      bag.write("/imu0", m.header.stamp, m);
    }
  }
  BagImportOptions o;
  o.bag_path = bag_path;
  o.out_dir = tmp.dir + "/seq";
  o.calib_dir = std::string(VISO_SOURCE_DIR) + "/tests/io/data/kalibr_euroc";
  const BagImportResult r = import_bag(o);
  CHECK(r.missing_sensor_yaml.empty());
  const SensorInfo imu = read_sensor_yaml(o.out_dir + "/mav0/imu0/sensor.yaml", "imu0");
  REQUIRE(imu.imu);
  CHECK(imu.imu->gyroscope_noise_density == 1.6968e-04);
  CHECK(imu.rate_hz == 200.0);
}

TEST_CASE("import-bag: FluidPressure to depth0, a gauge or millibar pressure refused and named", "[tools][bag]") {
  const fs::path dir = viso_test::process_temp_dir() / "bag_depth";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bag_path = (dir / "depth.bag").string();
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    for (int k = 0; k < 40; ++k) {
      const TimeNs t = 1000000000LL + 5000000LL * k;
      sensor_msgs::Imu imu;
      imu.header.stamp = ros_time(t);
      imu.linear_acceleration.z = 9.81;
      imu.angular_velocity.x = 0.01 * k;
      bag.write("/imu", ros_time(t), imu);
    }
    const double pressures[6] = {111325.25, 111330.5, 10.0, 1113.3, 111331.75, 111340.0};  // gauge, mbar
    // Header stamps (the sensor's clock; the fifth goes back), received 20 ms apart.
    const TimeNs stamps[6] = {1000000000LL, 1020000000LL, 1040000000LL, 1060000000LL, 1010000000LL, 1100000000LL};
    for (int k = 0; k < 6; ++k) {
      sensor_msgs::FluidPressure p;
      p.header.stamp = ros_time(stamps[k]);
      p.fluid_pressure = pressures[k];
      p.variance = 400.0;
      bag.write("/mavros/imu/static_pressure", ros_time(1000000000LL + 20000000LL * k), p);
    }
  }
  BagImportOptions o;
  o.bag_path = bag_path;
  o.out_dir = (dir / "seq").string();
  const BagImportResult r = import_bag(o);
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(all);
  const BagTopicCount* depth = nullptr;
  for (const auto& t : r.topics)
    if (t.sensor == "depth0") depth = &t;
  REQUIRE(depth);
  CHECK(depth->topic == "/mavros/imu/static_pressure");
  CHECK(depth->messages == 6);
  CHECK(depth->written == 3);
  CHECK(depth->skipped == 3);
  CHECK(all.find("message 2: fluid_pressure 10.0") != std::string::npos);
  CHECK(all.find("message 3: fluid_pressure 1113.3") != std::string::npos);
  CHECK(all.find("not an absolute pressure in Pa") != std::string::npos);
  CHECK(all.find("message 4: stamp 1010000000 ns is not after") != std::string::npos);
  // No calibration was given: depth0's sensor.yaml is listed as missing, not invented.
  bool listed = false;
  for (const auto& m : r.missing_sensor_yaml) listed = listed || m.find("depth0/sensor.yaml") != std::string::npos;
  CHECK(listed);
  std::ifstream f(o.out_dir + "/mav0/depth0/data.csv");
  std::string header, a, b, c;
  std::getline(f, header), std::getline(f, a), std::getline(f, b), std::getline(f, c);
  CHECK(a == "1000000000,111325.25,0");
  CHECK(b == "1020000000,111330.5,0");
  CHECK(c == "1100000000,111340,0");
}

TEST_CASE("import-bag: a DVL's TwistWithCovarianceStamped to velocity-only dvl0 pings, bad ones named",
          "[tools][bag][dvl]") {
  const fs::path dir = viso_test::process_temp_dir() / "bag_dvl";
  fs::remove_all(dir);
  fs::create_directories(dir / "calib" / "dvl0");
  fs::create_directories(dir / "calib" / "imu0");
  std::ofstream(dir / "calib" / "imu0" / "sensor.yaml")
      << "sensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"
         "rate_hz: 200\ngyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\n"
         "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n";
  std::ofstream(dir / "calib" / "dvl0" / "sensor.yaml")
      << "%YAML:1.0\nsensor_type: dvl\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0.05, 0, -1, 0, 0, 0, 0, -1, "
         "-0.16, 0, 0, 0, 1]\nrate_hz: 8\nbeam_sigma_m_s: 0.01\n";
  const std::string bag_path = (dir / "dvl.bag").string();
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    for (int k = 0; k < 40; ++k) {
      const TimeNs t = 1000000000LL + 5000000LL * k;
      sensor_msgs::Imu imu;
      imu.header.stamp = ros_time(t);
      imu.linear_acceleration.z = 9.81;
      imu.angular_velocity.z = 0.001 * k;
      bag.write("/imu", ros_time(t), imu);
    }
    // 0: good, sigma 2 cm/s on its worst axis; 1: no bottom lock (covariance[0] = -1); 2: NaN;
    // 3: 25 m/s; 4: good without a covariance (fom 0: the filter's floor applies).
    const double vx[5] = {0.25, 0.0, std::nan(""), 25.0, -0.125};
    for (int k = 0; k < 5; ++k) {
      geometry_msgs::TwistWithCovarianceStamped m;
      m.header.stamp = ros_time(1000000000LL + 40000000LL * k);
      m.header.frame_id = "dvl_link";
      m.twist.twist.linear.x = vx[k];
      m.twist.twist.linear.y = -0.03125;
      m.twist.twist.linear.z = 0.0078125;
      if (k == 0) m.twist.covariance[0] = 1e-4, m.twist.covariance[7] = 4e-4, m.twist.covariance[14] = 1e-5;
      if (k == 1) m.twist.covariance[0] = -1.0;
      bag.write("/dvl/twist", ros_time(1000000000LL + 40000000LL * k), m);
    }
  }
  BagImportOptions o;
  o.bag_path = bag_path;
  o.out_dir = (dir / "seq").string();
  o.calib_dir = (dir / "calib").string();
  const BagImportResult r = import_bag(o);
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(all);
  const BagTopicCount* dvl = nullptr;
  for (const auto& t : r.topics)
    if (t.sensor == "dvl0") dvl = &t;
  REQUIRE(dvl);
  CHECK(dvl->topic == "/dvl/twist");
  CHECK(dvl->messages == 5);
  CHECK(dvl->written == 3);
  CHECK(dvl->skipped == 2);
  CHECK(all.find("message 2: twist linear velocity not finite or over 20 m/s") != std::string::npos);
  CHECK(all.find("message 3: twist linear velocity") != std::string::npos);
  // The folder reads back: velocity-only pings, the one without bottom lock invalid.
  DatasetReaderOptions ro;
  ro.use_dvl = true;
  DatasetReader reader(o.out_dir, ro);
  std::vector<DvlSample> pings;
  Measurement m;
  while (reader.next(&m))
    if (const auto* d = std::get_if<DvlSample>(&m)) pings.push_back(*d);
  REQUIRE(pings.size() == 3);
  CHECK(pings[0].valid);
  CHECK_FALSE(pings[0].has_beams);
  CHECK(pings[0].v_D_mps == Vec3(0.25, -0.03125, 0.0078125));
  CHECK(pings[0].fom_mps == Approx(0.02));
  CHECK(pings[0].t_ns == 1000000000LL);
  CHECK_FALSE(pings[1].valid);
  CHECK(pings[2].valid);
  CHECK_FALSE(pings[2].has_beams);
  CHECK(pings[2].v_D_mps.x() == -0.125);
  CHECK(pings[2].fom_mps == 0.0);
  CHECK(pings[2].t_ns == 1160000000LL);
}

#endif
