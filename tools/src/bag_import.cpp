#include "viso/tools/bag_import.h"

#include "viso/io/csv.h"

#ifdef VISO_HAVE_ROSBAG
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "bag_read.h"
#include "viso/core/messages.h"
#include "viso/io/dataset.h"
#include "viso/io/kalibr.h"
#include "viso/io/pcd.h"
#include "viso/io/sensor_yaml.h"
#include "viso/tools/bag_messages.h"
#endif

namespace viso {

#ifndef VISO_HAVE_ROSBAG

bool bag_import_available() { return false; }

BagImportResult import_bag(const BagImportOptions& options, const std::function<void(double, long long)>&) {
  throw InputError(options.bag_path +
                   ": this build has no ROS bag support (install librosbag-storage-dev and "
                   "libsensor-msgs-dev, then configure and build again)");
}

#else

bool bag_import_available() { return true; }

namespace {

namespace fs = std::filesystem;

constexpr const char* kImu = "sensor_msgs/Imu";
constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kCloud = "sensor_msgs/PointCloud2";
constexpr const char* kPressure = "sensor_msgs/FluidPressure";
constexpr const char* kTwist = "geometry_msgs/TwistWithCovarianceStamped";
constexpr int kNamedSkips = 20;  // skipped messages named one by one in the warnings

TimeNs to_ns(const ros::Time& t) { return static_cast<TimeNs>(t.sec) * 1000000000LL + static_cast<TimeNs>(t.nsec); }

std::string list_topics(const std::map<std::string, std::string>& types) {
  std::string s;
  for (const auto& [t, ty] : types) s += (s.empty() ? "" : ", ") + t + " (" + ty + ")";
  return s.empty() ? "none" : s;
}

// The topic for a sensor: the one named (checked against the bag), else the only one of its types.
std::string pick_topic(const std::string& bag, const std::map<std::string, std::string>& types,
                       const std::string& named, const std::vector<std::string>& want, const std::string& option) {
  auto ok_type = [&](const std::string& ty) { return std::find(want.begin(), want.end(), ty) != want.end(); };
  if (!named.empty()) {
    auto it = types.find(named);
    if (it == types.end())
      throw InputError(bag + ": topic " + named + " is not in the bag (topics: " + list_topics(types) + ")");
    if (!ok_type(it->second))
      throw InputError(bag + ": topic " + named + " is " + it->second + ", not " + want.front());
    return named;
  }
  std::vector<std::string> found;
  for (const auto& [t, ty] : types)
    if (ok_type(ty)) found.push_back(t);
  if (found.size() > 1) {
    std::string l;
    for (const auto& t : found) l += (l.empty() ? "" : ", ") + t;
    throw InputError(bag + ": several " + want.front() + " topics (" + l + "): choose one with " + option);
  }
  return found.empty() ? std::string() : found.front();
}

// One IMU message as read, with the fields its message marks present.
struct ImuRecord {
  ImuSample s;
  bool has_gyro, has_accel;
};

// Whether a stream carries a field: not marked absent, and not zero throughout.
bool carries(const std::vector<ImuRecord>& v, bool gyro) {
  bool any_marked = false, any_nonzero = false;
  for (const ImuRecord& r : v) {
    if (gyro ? r.has_gyro : r.has_accel) any_marked = true;
    if ((gyro ? r.s.gyro_radps : r.s.accel_mps2).squaredNorm() > 0.0) any_nonzero = true;
  }
  return any_marked && any_nonzero;
}

double rate_hz(const std::vector<ImuRecord>& v) {
  return v.size() < 2 ? 0.0 : static_cast<double>(v.size() - 1) / ns_to_sec(v.back().s.t_ns - v.front().s.t_ns);
}

// The IMU rows: one topic as it is, or a gyroscope and an accelerometer topic merged on the faster
// one's stamps, the other's field linearly interpolated (samples outside its span dropped). A
// topic that lacks a field is refused, never written with zeros.
void write_imu(const std::string& bag, const BagTopicChoice& topics,
               std::map<std::string, std::vector<ImuRecord> >& streams, BagImportResult& res,
               std::map<std::string, int>& idx, std::ofstream& csv) {
  auto row = [&](const ImuSample& m) {
    csv << m.t_ns << ',' << m.gyro_radps.x() << ',' << m.gyro_radps.y() << ',' << m.gyro_radps.z() << ','
        << m.accel_mps2.x() << ',' << m.accel_mps2.y() << ',' << m.accel_mps2.z() << '\n';
  };
  auto lacks = [&](const std::string& topic, bool gyro) {
    return InputError(bag + ": " + topic + " carries no " + (gyro ? "angular velocity" : "linear acceleration") +
                      " (its messages mark it absent with covariance[0] = -1, or it is zero throughout): " +
                      (gyro ? "an accelerometer" : "a gyroscope") +
                      "-only topic; name both with --imu-gyro and --imu-accel to merge them");
  };
  if (topics.imu_a.empty()) {
    std::vector<ImuRecord>& v = streams[topics.imu];
    if (v.empty()) return;
    for (const bool gyro : {true, false})
      if (!carries(v, gyro)) throw lacks(topics.imu, gyro);
    for (const ImuRecord& r : v) row(r.s);
    res.topics[idx[topics.imu]].written += static_cast<long long>(v.size());
    return;
  }
  std::string g = topics.imu_a, a = topics.imu_b;
  const bool a_gyro = carries(streams[topics.imu_a], true), a_accel = carries(streams[topics.imu_a], false);
  const bool b_gyro = carries(streams[topics.imu_b], true), b_accel = carries(streams[topics.imu_b], false);
  if (!topics.imu_roles_known) {
    if (a_gyro && !a_accel && b_accel && !b_gyro) {
    } else if (b_gyro && !b_accel && a_accel && !a_gyro) {
      std::swap(g, a);
    } else {
      throw InputError(bag + ": several sensor_msgs/Imu topics (" + topics.imu_a + ", " + topics.imu_b +
                       "): choose one with --imu, or name a gyroscope and an accelerometer topic with --imu-gyro "
                       "and --imu-accel");
    }
  } else {
    if (!a_gyro) throw lacks(g, true);
    if (!b_accel) throw lacks(a, false);
  }
  const std::vector<ImuRecord>& G = streams[g];
  const std::vector<ImuRecord>& A = streams[a];
  const bool gyro_faster = rate_hz(G) >= rate_hz(A);
  const std::vector<ImuRecord>& fast = gyro_faster ? G : A;
  const std::vector<ImuRecord>& slow = gyro_faster ? A : G;
  long long written = 0, outside = 0;
  std::size_t j = 0;
  for (const ImuRecord& r : fast) {
    const TimeNs t = r.s.t_ns;
    while (j + 1 < slow.size() && slow[j + 1].s.t_ns < t) ++j;
    if (slow.size() < 2 || t < slow[j].s.t_ns || t > slow[j + 1].s.t_ns) {
      ++outside;
      continue;
    }
    const ImuSample& p = slow[j].s;
    const ImuSample& q = slow[j + 1].s;
    const double u = static_cast<double>(t - p.t_ns) / static_cast<double>(q.t_ns - p.t_ns);
    ImuSample m = r.s;
    if (gyro_faster)
      m.accel_mps2 = (1.0 - u) * p.accel_mps2 + u * q.accel_mps2;
    else
      m.gyro_radps = (1.0 - u) * p.gyro_radps + u * q.gyro_radps;
    row(m);
    ++written;
  }
  res.topics[idx[gyro_faster ? g : a]].written += written;
  res.topics[idx[gyro_faster ? a : g]].written += static_cast<long long>(slow.size());
  char buf[400];
  std::snprintf(buf, sizeof(buf),
                "IMU merged: gyroscope %s (%.1f Hz) and accelerometer %s (%.1f Hz) on the %s's stamps, the %s "
                "linearly interpolated: %lld rows, %lld outside the other's span dropped",
                g.c_str(), rate_hz(G), a.c_str(), rate_hz(A), gyro_faster ? "gyroscope" : "accelerometer",
                gyro_faster ? "acceleration" : "angular velocity", written, outside);
  res.notes.push_back(buf);
}

// Kalibr's camchain-imucam file in a folder (and its imu.yaml), when it has one.
std::optional<KalibrRig> find_kalibr(const std::string& dir) {
  std::error_code ec;
  std::string camchain, imu;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.find("camchain-imucam") != std::string::npos && e.path().extension() == ".yaml") camchain = e.path().string();
    if ((n == "imu.yaml" || n.find("imu-") == 0) && e.path().extension() == ".yaml") imu = e.path().string();
  }
  if (camchain.empty()) return std::nullopt;
  return read_kalibr(camchain, imu);
}

}  // namespace

BagTopicChoice choose_bag_topics(const std::string& bag_path, const std::map<std::string, std::string>& types,
                                 const BagImportOptions& options) {
  const BagImportOptions& o = options;
  BagTopicChoice c;
  if (!o.imu_gyro_topic.empty() || !o.imu_accel_topic.empty()) {
    if (o.imu_gyro_topic.empty() || o.imu_accel_topic.empty() || !o.imu_topic.empty())
      throw InputError(bag_path + ": give --imu-gyro and --imu-accel together, without --imu");
    c.imu_a = pick_topic(bag_path, types, o.imu_gyro_topic, {kImu}, "--imu-gyro");
    c.imu_b = pick_topic(bag_path, types, o.imu_accel_topic, {kImu}, "--imu-accel");
    c.imu_roles_known = true;
  } else if (o.imu_topic.empty()) {
    std::vector<std::string> imus;
    for (const auto& [t, ty] : types)
      if (ty == kImu) imus.push_back(t);
    if (imus.size() == 2) c.imu_a = imus[0], c.imu_b = imus[1];  // perhaps split: decided by content
  }
  const bool split = !c.imu_a.empty();
  const std::string imu_topic = split ? std::string() : pick_topic(bag_path, types, o.imu_topic, {kImu}, "--imu");
  const std::string sonar_topic = pick_topic(bag_path, types, o.sonar_topic, {kCloud}, "--sonar");
  c.depth = pick_topic(bag_path, types, o.depth_topic, {kPressure}, "--depth");
  c.dvl = pick_topic(bag_path, types, o.dvl_topic, {kTwist}, "--dvl");
  std::string cam0 = o.cam0_topic, cam1 = o.cam1_topic;
  for (const std::string* t : {&cam0, &cam1})
    if (!t->empty()) pick_topic(bag_path, types, *t, {kImage, kCompressed}, "--cam0");
  if (cam0.empty() && cam1.empty()) {
    std::vector<std::string> imgs;
    for (const auto& [t, ty] : types)
      if (ty == kImage || ty == kCompressed) imgs.push_back(t);
    if (imgs.size() > 2) {
      std::string l;
      for (const auto& t : imgs) l += (l.empty() ? "" : ", ") + t;
      throw InputError(bag_path + ": " + std::to_string(imgs.size()) + " image topics (" + l +
                       "): choose with --cam0 and --cam1");
    }
    if (imgs.size() == 2) {
      auto is_left = [](const std::string& t) {
        return t.find("left") != std::string::npos || t.find("cam0") != std::string::npos;
      };
      const bool swap = !is_left(imgs[0]) && is_left(imgs[1]);
      cam0 = imgs[swap ? 1 : 0];
      cam1 = imgs[swap ? 0 : 1];
    } else if (imgs.size() == 1) {
      cam0 = imgs[0];
    }
  }
  if (imu_topic.empty() && !split)
    throw InputError(bag_path + ": no " + std::string(kImu) + " topic (topics: " + list_topics(types) + ")");

  c.imu = imu_topic, c.sonar = sonar_topic, c.cam0 = cam0, c.cam1 = cam1;
  return c;
}

BagImportResult import_bag(const BagImportOptions& o, const std::function<void(double, long long)>& progress) {
  rosbag::Bag bag;
  std::map<std::string, std::string> types = bag::open_bag(o.bag_path, &bag);
  const BagTopicChoice topics = choose_bag_topics(o.bag_path, types, o);
  const std::string imu_topic = topics.imu, sonar_topic = topics.sonar;
  const std::string cam0 = topics.cam0, cam1 = topics.cam1;

  BagImportResult res;
  std::map<std::string, int> idx;  // topic -> index in res.topics
  auto add_topic = [&](const std::string& sensor, const std::string& topic) {
    if (topic.empty()) return;
    idx[topic] = static_cast<int>(res.topics.size());
    res.topics.push_back({sensor, topic, types[topic]});
  };
  add_topic("imu0", imu_topic);
  add_topic("imu0", topics.imu_a);
  add_topic("imu0", topics.imu_b);
  add_topic("cam0", cam0);
  add_topic("cam1", cam1);
  add_topic("sonar0", sonar_topic);
  add_topic("depth0", topics.depth);
  add_topic("dvl0", topics.dvl);

  const fs::path mav = fs::path(o.out_dir) / "mav0";
  std::ofstream imu_csv, cam_csv[2], sonar_csv, depth_csv, dvl_csv;
  auto open_csv = [&](std::ofstream& f, const fs::path& dir, const char* header) {
    fs::create_directories(dir);
    f.open(dir / "data.csv");
    if (!f) throw InputError((dir / "data.csv").string() + ": cannot write file");
    f << header << '\n' << std::setprecision(17);
  };
  open_csv(imu_csv, mav / "imu0",
           "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
           "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]");
  const bool stereo = !cam0.empty() && !cam1.empty();
  for (int c = 0; c < (stereo ? 2 : cam0.empty() ? 0 : 1); ++c) {
    open_csv(cam_csv[c], mav / (c ? "cam1" : "cam0"), "#timestamp [ns],filename");
    fs::create_directories(mav / (c ? "cam1" : "cam0") / "data");
  }
  if (!sonar_topic.empty()) {
    open_csv(sonar_csv, mav / "sonar0", "#timestamp [ns],filename");
    fs::create_directories(mav / "sonar0" / "data");
  }
  if (!topics.depth.empty()) {
    open_csv(depth_csv, mav / "depth0", "#timestamp [ns],pressure [Pa],temperature [degC]");
    res.notes.push_back(topics.depth + ": sensor_msgs/FluidPressure carries no temperature: depth0's is written as 0");
  }
  if (!topics.dvl.empty()) {
    open_csv(dvl_csv, mav / "dvl0", dvl_csv_header());
    res.notes.push_back(topics.dvl +
                        ": a twist carries no beams or altitude: dvl0's pings are velocity-only, their "
                        "sigma the covariance's (the frame must be the DVL's, as dvl0's T_BS)");
  }

  int named_skips = 0;
  long long skips = 0;
  // A skipped message: counted on its topic, and named in the warnings while fewer than
  // kNamedSkips have been.
  auto skip_named = [&](BagTopicCount& c, const std::string& what) {
    ++c.skipped;
    ++skips;
    if (named_skips < kNamedSkips) {
      ++named_skips;
      res.warnings.push_back(o.bag_path + ": " + c.topic + " " + what + ", skipped");
    }
  };
  auto skip = [&](BagTopicCount& c, long long index, const std::string& why) {
    skip_named(c, "message " + std::to_string(index) + ": " + why);
  };
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, o.png_compression};
  cv::Size image_size[2];  // of each camera's first written image
  auto write_image = [&](int cam, TimeNs t_ns, const cv::Mat& im) {
    const std::string name = std::to_string(t_ns) + ".png";
    const fs::path p = mav / (cam ? "cam1" : "cam0") / "data" / name;
    if (!cv::imwrite(p.string(), im, png)) throw InputError(p.string() + ": cannot write image");
    cam_csv[cam] << t_ns << ',' << name << '\n';
    ++res.topics[idx[cam ? cam1 : cam0]].written;
    if (image_size[cam].empty()) image_size[cam] = im.size();
  };
  bag::StereoPairer pairer(static_cast<TimeNs>(std::llround(o.max_pair_offset_s * 1e9)));
  const bag::StereoPairer::PairFn write_pair = [&](TimeNs t, cv::Mat& left, cv::Mat& right) {
    write_image(0, t, left);
    write_image(1, t, right);  // the pair's stamp: cam0's
    ++res.stereo_pairs;
  };
  const bag::StereoPairer::UnpairedFn unpaired = [&](int cam, TimeNs t) {
    skip_named(res.topics[idx[cam ? cam1 : cam0]], "image at " + std::to_string(t) + " ns has no partner within " +
                                                       std::to_string(o.max_pair_offset_s) + " s");
  };

  std::map<std::string, std::vector<ImuRecord> > imu_streams;  // written at the end: a split IMU is merged
  std::vector<std::string> wanted;
  for (const auto& t : res.topics) wanted.push_back(t.topic);
  rosbag::View view(bag, rosbag::TopicQuery(wanted));
  const double total = std::max<double>(1.0, view.size());
  std::map<std::string, TimeNs> last_t;
  bool warned_zero_stamp = false;
  long long read = 0;
  std::vector<std::uint8_t> bytes;
  for (const rosbag::MessageInstance& mi : view) {
    ++read;
    if (progress && read % 500 == 0) progress(read / total, read);
    BagTopicCount& c = res.topics[idx[mi.getTopic()]];
    const long long index = c.messages++;
    auto stamp = [&](const ros::Time& header) {
      if (!o.use_bag_time && !header.isZero()) return to_ns(header);
      if (!o.use_bag_time && !warned_zero_stamp) {
        warned_zero_stamp = true;
        res.warnings.push_back(o.bag_path + ": " + c.topic + " message " + std::to_string(index) +
                               " has no header stamp: the bag's receive time is used where a stamp is zero");
      }
      return to_ns(mi.getTime());
    };
    auto in_order = [&](TimeNs t) {
      auto it = last_t.find(c.topic);
      if (it != last_t.end() && t <= it->second) {
        skip(
            c, index,
            "stamp " + std::to_string(t) + " ns is not after the previous one (" + std::to_string(it->second) + " ns)");
        return false;
      }
      last_t[c.topic] = t;
      return true;
    };
    // The message's bytes, decoded by the checked path (bag_messages.h).
    std::string why;
    bag::DecodedMessage d;
    if (!bag::decode_instance(mi, *bag::kind_of(c.type), &bytes, &d, &why)) {
      skip(c, index, why);
      continue;
    }
    const TimeNs t = stamp(ros::Time().fromNSec(static_cast<std::uint64_t>(d.header_stamp_ns)));
    if (!in_order(t)) continue;
    if (c.sensor == "imu0") {
      d.imu.t_ns = t;
      imu_streams[c.topic].push_back({d.imu, d.imu_has_gyro, d.imu_has_accel});
    } else if (c.sensor == "cam0" || c.sensor == "cam1") {
      const int cam = c.sensor == "cam1" ? 1 : 0;
      if (stereo) {
        pairer.add(cam, t, d.image, write_pair, unpaired);
      } else {
        write_image(0, t, d.image);
      }
    } else if (c.sensor == "depth0") {
      depth_csv << t << ',' << d.pressure.pressure_pa << ",0\n";
      ++c.written;
    } else if (c.sensor == "dvl0") {
      d.dvl.t_ns = t;
      write_dvl_row(dvl_csv, d.dvl);
      ++c.written;
    } else {
      d.scan.t_ns = t;
      const std::string name = std::to_string(t) + ".pcd";
      write_pcd((mav / "sonar0" / "data" / name).string(), d.scan);
      sonar_csv << t << ',' << name << '\n';
      ++c.written;
    }
  }
  write_imu(o.bag_path, topics, imu_streams, res, idx, imu_csv);
  if (stereo) {
    long long left = 0, right = 0;
    pairer.flush(&left, &right);
    res.topics[idx[cam0]].skipped += left;
    res.topics[idx[cam1]].skipped += right;
    skips += left + right;
  }
  if (progress) progress(1.0, read);
  if (skips > named_skips)
    res.warnings.push_back(o.bag_path + ": " + std::to_string(skips - named_skips) +
                           " more messages skipped (per topic in the summary)");

  // Calibration: sensor.yaml per written sensor, copied from calib_dir, or written from the
  // Kalibr files it holds.
  const std::optional<KalibrRig> kalibr = o.calib_dir.empty() ? std::nullopt : find_kalibr(o.calib_dir);
  if (kalibr) res.notes.push_back("calibration from Kalibr's files in " + o.calib_dir);
  for (const BagTopicCount& c : res.topics) {
    if (c.written == 0) continue;
    const fs::path dst = mav / c.sensor / "sensor.yaml";
    bool copied = false;
    if (kalibr) {
      const std::optional<SensorInfo> info = c.sensor == "cam0"   ? std::optional<SensorInfo>(kalibr->cam0)
                                             : c.sensor == "cam1" ? kalibr->cam1
                                             : c.sensor == "imu0" ? kalibr->imu0
                                                                  : std::nullopt;
      if (info) {
        write_sensor_yaml(dst.string(), *info);
        copied = true;
      }
    }
    if (!copied && !o.calib_dir.empty()) {
      for (const fs::path& src : {fs::path(o.calib_dir) / "mav0" / c.sensor / "sensor.yaml",
                                  fs::path(o.calib_dir) / c.sensor / "sensor.yaml"}) {
        if (fs::exists(src)) {
          fs::copy_file(src, dst, fs::copy_options::overwrite_existing);
          copied = true;
          break;
        }
      }
    }
    if (!copied && !fs::exists(dst)) res.missing_sensor_yaml.push_back(dst.string());
    // The calibration must be of these images: `viso run` skips every frame of another size.
    const int cam = c.sensor == "cam0" ? 0 : c.sensor == "cam1" ? 1 : -1;
    if (cam >= 0 && fs::exists(dst)) {
      const SensorInfo info = read_sensor_yaml(dst.string(), c.sensor);
      if (info.camera && (info.camera->width != image_size[cam].width || info.camera->height != image_size[cam].height))
        res.warnings.push_back(dst.string() + ": resolution " + std::to_string(info.camera->width) + "x" +
                               std::to_string(info.camera->height) + " but " + c.topic + "'s images are " +
                               std::to_string(image_size[cam].width) + "x" + std::to_string(image_size[cam].height) +
                               ": viso run will skip every frame (give the calibration of this camera mode)");
    }
  }
  for (const std::string& m : res.missing_sensor_yaml)
    res.warnings.push_back(
        m + " is missing: a bag holds no calibration (give --calib DIR with <sensor>/sensor.yaml files)");
  return res;
}

#endif

}  // namespace viso
