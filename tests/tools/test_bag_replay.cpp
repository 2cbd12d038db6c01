// ROS bags as untrusted input and as a live source: a message's length fields are checked before
// roscpp deserialises it (a corrupt length is refused, not allocated), and `viso live --replay
// REC.bag` of a simulated VISO sequence written as a bag (IMU, PNG-compressed stereo, sonar point
// clouds) gives viso run's trajectory on the sequence.
#include <catch2/catch.hpp>

#ifdef VISO_HAVE_ROSBAG
#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "../common/process_temp_dir.h"
#include "viso/io/dataset.h"
#include "viso/io/sensor_yaml.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/bag_export.h"
#include "viso/tools/bag_import.h"
#include "viso/tools/bag_messages.h"
#include "viso/tools/live_run.h"
#include "viso/tools/run.h"
#include "viso/tools/sequence_reader.h"

namespace fs = std::filesystem;
using namespace viso;

namespace {

ros::Time ros_time(TimeNs t) {
  return ros::Time(static_cast<std::uint32_t>(t / 1000000000LL), static_cast<std::uint32_t>(t % 1000000000LL));
}

template <class M>
std::vector<std::uint8_t> serialize(const M& m) {
  std::vector<std::uint8_t> b(ros::serialization::serializationLength(m));
  ros::serialization::OStream s(b.data(), static_cast<std::uint32_t>(b.size()));
  ros::serialization::serialize(s, m);
  return b;
}

std::string read_file(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("bag messages: decoded as written, every length field and a compressed image's size checked first",
          "[tools][bag]") {
  sensor_msgs::Image im;
  im.header.stamp = ros::Time(100, 5);
  im.height = 4, im.width = 6, im.encoding = "mono8", im.step = 6;
  im.data.assign(24, 7);
  std::vector<std::uint8_t> b = serialize(im);
  bag::DecodedMessage d;
  std::string why;
  REQUIRE(bag::decode_message(bag::MessageKind::Image, b.data(), b.size(), &d, &why));
  CHECK(d.header_stamp_ns == 100000000005LL);
  CHECK(d.image.cols == 6);
  CHECK(d.image.at<std::uint8_t>(3, 5) == 7);
  // The data's length field (the last 4 bytes before the 24 pixels) claims 4 GB: refused before
  // roscpp would size a vector from it.
  const std::uint32_t huge = 0xFFFFFFF0u;
  std::memcpy(b.data() + b.size() - 24 - 4, &huge, 4);
  CHECK_FALSE(bag::decode_message(bag::MessageKind::Image, b.data(), b.size(), &d, &why));
  CHECK(why.find("do not hold") != std::string::npos);
  // A 16-bit image whose step is odd is refused (the fuzzer's find: OpenCV threw from cv::Mat).
  sensor_msgs::Image odd = im;
  odd.encoding = "mono16", odd.width = 2, odd.step = 5;
  const std::vector<std::uint8_t> ob = serialize(odd);
  CHECK_FALSE(bag::decode_message(bag::MessageKind::Image, ob.data(), ob.size(), &d, &why));
  CHECK(why.find("not a multiple of its 2-byte values") != std::string::npos);
  // Every truncation of a point cloud is refused, none crashes.
  sensor_msgs::PointCloud2 c;
  c.height = 1, c.width = 2, c.point_step = 12, c.row_step = 24;
  for (const char* n : {"x", "y", "z"}) {
    sensor_msgs::PointField f;
    f.name = n, f.offset = static_cast<std::uint32_t>(4 * c.fields.size()), f.datatype = 7, f.count = 1;
    c.fields.push_back(f);
  }
  c.data.assign(24, 0);
  const std::vector<std::uint8_t> cb = serialize(c);
  REQUIRE(bag::decode_message(bag::MessageKind::PointCloud2, cb.data(), cb.size(), &d, &why));
  CHECK(d.scan.points_So_m.size() == 2);
  for (std::size_t n = 0; n < cb.size(); ++n)
    CHECK_FALSE(bag::decode_message(bag::MessageKind::PointCloud2, cb.data(), n, &d, &why));
  // A cloud of no points and four billion rows is an empty scan, at once (the fuzzer's find: it
  // looped over the empty rows for seconds).
  sensor_msgs::PointCloud2 empty = c;
  empty.width = 0, empty.height = 0xFFFFFFF0u, empty.row_step = 0;
  empty.data.clear();
  const std::vector<std::uint8_t> eb = serialize(empty);
  REQUIRE(bag::decode_message(bag::MessageKind::PointCloud2, eb.data(), eb.size(), &d, &why));
  CHECK(d.scan.points_So_m.empty());
  // A point field whose offset wraps 32 bits is outside the point, not before it.
  c.fields[2].offset = 0xFFFFFFFEu;
  const std::vector<std::uint8_t> wrap = serialize(c);
  CHECK_FALSE(bag::decode_message(bag::MessageKind::PointCloud2, wrap.data(), wrap.size(), &d, &why));
  CHECK(why.find("outside the point") != std::string::npos);
  // A PNG whose header claims 100000 x 100000 pixels is refused before it is decoded.
  sensor_msgs::CompressedImage ci;
  ci.format = "png";
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(3)), ci.data);
  const std::uint8_t side[4] = {0x00, 0x01, 0x86, 0xA0};  // 100000, big-endian
  std::memcpy(ci.data.data() + 16, side, 4);
  std::memcpy(ci.data.data() + 20, side, 4);
  const std::vector<std::uint8_t> pb = serialize(ci);
  CHECK_FALSE(bag::decode_message(bag::MessageKind::CompressedImage, pb.data(), pb.size(), &d, &why));
  CHECK(why.find("100000x100000") != std::string::npos);
}

TEST_CASE("viso live --replay REC.bag: a VISO sequence as a bag gives viso run's trajectory", "[live][integration]") {
  const fs::path dir = viso_test::process_temp_dir() / "live_bag";
  fs::remove_all(dir);
  sim::SimConfig c = sim::make_preset("tank_normal");
  c.duration_s = 5.0;
  c.seed = 12;
  const std::string seq = (dir / "seq").string();
  sim::simulate_sequence(c, seq);
  RunOptions ro;
  ro.sequence = seq;
  ro.out_dir = (dir / "run").string();
  ro.config.run.mode = "viso";
  ro.config.run.build_map = false;
  ro.write_map = false;
  ro.plots = false;
  run_sequence(ro);

  // The sequence as a bag: the IMU, each camera's PNGs as CompressedImage, the scans as clouds.
  const std::string bag_path = (dir / "rec.bag").string();
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    DatasetReaderOptions o = sequence_reader_options();
    DatasetReader reader(seq, o);
    Measurement m;
    while (reader.next(&m)) {
      const TimeNs t = timestamp_of(m);
      if (const auto* s = std::get_if<ImuSample>(&m)) {
        sensor_msgs::Imu msg;
        msg.header.stamp = ros_time(t);
        msg.angular_velocity.x = s->gyro_radps.x(), msg.angular_velocity.y = s->gyro_radps.y();
        msg.angular_velocity.z = s->gyro_radps.z();
        msg.linear_acceleration.x = s->accel_mps2.x(), msg.linear_acceleration.y = s->accel_mps2.y();
        msg.linear_acceleration.z = s->accel_mps2.z();
        bag.write("/imu", ros_time(t), msg);
      } else if (const auto* f = std::get_if<StereoFrame>(&m)) {
        for (int k = 0; k < 2; ++k) {
          sensor_msgs::CompressedImage msg;
          msg.header.stamp = ros_time(t);
          msg.format = "bgr8; png compressed";
          cv::imencode(".png", k ? f->right : f->left, msg.data);
          bag.write(k ? "/stereo/right/compressed" : "/stereo/left/compressed", ros_time(t), msg);
        }
      } else if (const auto* s = std::get_if<SonarScan>(&m)) {
        sensor_msgs::PointCloud2 msg;
        msg.header.stamp = ros_time(t);
        msg.height = 1, msg.width = static_cast<std::uint32_t>(s->points_So_m.size());
        const char* names[4] = {"x", "y", "z", "intensity"};
        for (int k = 0; k < 4; ++k) {
          sensor_msgs::PointField pf;
          pf.name = names[k], pf.offset = static_cast<std::uint32_t>(4 * k), pf.datatype = 7, pf.count = 1;
          msg.fields.push_back(pf);
        }
        msg.point_step = 16, msg.row_step = 16 * msg.width;
        msg.data.resize(msg.row_step);
        for (std::size_t i = 0; i < s->points_So_m.size(); ++i) {
          std::memcpy(&msg.data[16 * i], s->points_So_m[i].data(), 12);
          std::memcpy(&msg.data[16 * i + 12], &s->intensity[i], 4);
        }
        bag.write("/sonar/points", ros_time(t), msg);
      }
    }
  }
  LiveOptions lo;
  lo.replay = bag_path;
  lo.rig = seq;
  lo.out_dir = (dir / "live").string();
  lo.speed = 2.0;
  lo.config = ro.config;
  // Generous limits: this test is about what the bag holds, not about a loaded machine's speed.
  lo.config.live.max_wait_ms = 1000.0;
  lo.config.live.max_lag_ms = 5000.0;
  const LiveResult r = run_live(lo, nullptr);
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(r.init_status << "\n" << all);
  CHECK(r.counts.frames_in == 100);
  CHECK(r.counts.scans_in == 25);
  CHECK(r.counts.frames_fed == r.counts.frames_in);
  CHECK(r.counts.scans_fed == r.counts.scans_in);
  CHECK(r.counts.imu_fed == r.counts.imu_in);
  CHECK(read_file(lo.out_dir + "/trajectory.txt") == read_file(ro.out_dir + "/trajectory.txt"));
  // Without a rig the bag is refused, saying why.
  lo.rig.clear();
  CHECK_THROWS_WITH(run_live(lo, nullptr), Catch::Contains("holds no calibration"));
}

TEST_CASE("export-bag then import-bag gives the sequence back: pixels, IMU, scans and DVL velocities to the last digit",
          "[tools][bag][integration]") {
  const fs::path dir = viso_test::process_temp_dir() / "bag_roundtrip";
  fs::remove_all(dir);
  sim::SimConfig c = sim::make_preset("tank_normal");
  c.duration_s = 1.5;
  c.seed = 13;
  const std::string seq = (dir / "seq").string();
  sim::simulate_sequence(c, seq);
  // A pressure sensor too (depth0): 40 Hz, values with all their digits.
  {
    SensorInfo d;
    d.name = "depth0";
    d.sensor_type = "pressure";
    d.rate_hz = 40;
    d.T_BS.p = Vec3(0.1, 0.0, -0.05);
    d.pressure = PressureSensorParams{};
    fs::create_directories(seq + "/mav0/depth0");
    write_sensor_yaml(seq + "/mav0/depth0/sensor.yaml", d);
    std::ofstream f(seq + "/mav0/depth0/data.csv");
    f << "#timestamp [ns],pressure [Pa],temperature [degC]\n" << std::setprecision(17);
    std::ifstream imu(seq + "/mav0/imu0/data.csv");
    std::string line;
    std::getline(imu, line);
    std::getline(imu, line);
    const long long t0 = std::stoll(line.substr(0, line.find(',')));
    for (int k = 0; k < 50; ++k) f << t0 + 25000000LL * k + 1234 << ',' << 111325.123456789 + 0.37 * k << ",12.5\n";
  }
  auto read_all = [](const std::string& folder) {
    DatasetReaderOptions ro;
    ro.use_depth = true;
    ro.use_dvl = true;
    DatasetReader reader(folder, ro);
    std::vector<Measurement> out;
    Measurement m;
    while (reader.next(&m)) out.push_back(m);
    return out;
  };
  const std::vector<Measurement> in = read_all(seq);
  for (const bool compressed : {false, true}) {
    const std::string name = compressed ? "png" : "raw";
    BagExportOptions eo;
    eo.seq_dir = seq;
    eo.bag_path = (dir / (name + ".bag")).string();
    eo.compressed_images = compressed;
    eo.compression = compressed ? "lz4" : "none";
    const BagExportResult er = export_bag(eo);
    BagImportOptions io;
    io.bag_path = eo.bag_path;
    io.out_dir = (dir / ("back_" + name)).string();
    io.calib_dir = seq;
    const BagImportResult ir = import_bag(io);
    INFO(name);
    CHECK(ir.missing_sensor_yaml.empty());
    const std::vector<Measurement> out = read_all(io.out_dir);
    REQUIRE(out.size() == in.size());
    CHECK(er.imu + er.stereo_frames + er.scans + er.pressure + er.dvl == static_cast<long long>(in.size()));
    CHECK(er.pressure == 50);
    CHECK(er.dvl > 10);  // the simulator's DVL, 1.5 s at 10-15 Hz
    long long differ = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      REQUIRE(in[i].index() == out[i].index());
      if (timestamp_of(in[i]) != timestamp_of(out[i])) ++differ;
      if (const auto* a = std::get_if<ImuSample>(&in[i])) {
        const auto& b = std::get<ImuSample>(out[i]);
        differ += a->gyro_radps != b.gyro_radps || a->accel_mps2 != b.accel_mps2;
      } else if (const auto* f = std::get_if<StereoFrame>(&in[i])) {
        const auto& g = std::get<StereoFrame>(out[i]);
        differ += f->left.size() != g.left.size() || f->left.type() != g.left.type() ||
                  cv::norm(f->left, g.left, cv::NORM_INF) != 0.0 || cv::norm(f->right, g.right, cv::NORM_INF) != 0.0;
      } else if (const auto* p = std::get_if<PressureSample>(&in[i])) {
        const auto& q = std::get<PressureSample>(out[i]);
        differ += p->pressure_pa != q.pressure_pa || q.temperature_degc != 0.0;  // FluidPressure has no temperature
      } else if (const auto* d = std::get_if<DvlSample>(&in[i])) {
        // A twist holds v_D and its sigma: the pings come back velocity-only, the beams and the
        // altitude left behind.
        const auto& e = std::get<DvlSample>(out[i]);
        differ +=
            d->valid != e.valid || (d->valid && (e.has_beams || d->v_D_mps != e.v_D_mps || d->fom_mps != e.fom_mps));
      } else {
        const auto& a = std::get<SonarScan>(in[i]);
        const auto& b = std::get<SonarScan>(out[i]);
        differ += a.points_So_m != b.points_So_m || a.intensity != b.intensity;
      }
    }
    CHECK(differ == 0);
  }
}

#endif
