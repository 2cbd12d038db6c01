#include "viso/tools/bag_replay.h"

#include <filesystem>

#include "viso/core/errors.h"

#ifdef VISO_HAVE_ROSBAG
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "bag_read.h"
#include "viso/tools/bag_messages.h"
#endif

namespace viso {

bool is_bag_file(const std::string& path) {
  std::error_code ec;
  return std::filesystem::path(path).extension() == ".bag" && std::filesystem::is_regular_file(path, ec);
}

#ifndef VISO_HAVE_ROSBAG

std::unique_ptr<live::ReplaySource> open_bag_replay(const BagImportOptions& topics, const RigCalibration&,
                                                    const live::ReplayOptions&, EventFn) {
  throw InputError(topics.bag_path +
                   ": this build has no ROS bag support (install librosbag-storage-dev and libsensor-msgs-dev, then "
                   "configure and build again)");
}

#else

namespace {

class BagReplay : public live::ReplaySource {
 public:
  BagReplay(const BagImportOptions& o, const RigCalibration& rig, const live::ReplayOptions& opt, EventFn on_event)
      : o_(o), rig_(rig), opt_(opt), on_event_(std::move(on_event)) {
    if (!(opt_.speed > 0.0)) throw InputError("replay: --speed must be positive");
    std::map<std::string, std::string> types = bag::open_bag(o_.bag_path, &bag_);
    topics_ = choose_bag_topics(o_.bag_path, types, o_);
    if (!topics_.imu_a.empty())
      throw InputError(o_.bag_path + ": two sensor_msgs/Imu topics (" + topics_.imu_a + ", " + topics_.imu_b +
                       "): name one with --imu-topic, or, if they are a gyroscope and an accelerometer, import the "
                       "bag first (viso import-bag merges them) and replay the folder");
    if (!opt_.use_cameras) topics_.cam0.clear(), topics_.cam1.clear();
    if (!opt_.use_sonar) topics_.sonar.clear();
    if (!opt_.reader.use_depth) topics_.depth.clear();
    if (!opt_.reader.use_dvl) topics_.dvl.clear();
    auto need = [&](const std::string& topic, bool have, const char* sensor) {
      if (!topic.empty() && !have)
        throw InputError(o_.bag_path + ": " + topic + " needs the rig's " + sensor +
                         "/sensor.yaml (--rig names a folder with mav0/<sensor>/sensor.yaml)");
    };
    need(topics_.cam0, rig_.cam0.has_value(), "cam0");
    need(topics_.cam1, rig_.cam1.has_value(), "cam1");
    need(topics_.sonar, rig_.sonar0.has_value(), "sonar0");
    need(topics_.depth, rig_.depth0.has_value(), "depth0");
    need(topics_.dvl, rig_.dvl0.has_value(), "dvl0");
    for (const std::string* t :
         {&topics_.imu, &topics_.cam0, &topics_.cam1, &topics_.sonar, &topics_.depth, &topics_.dvl})
      if (!t->empty()) kinds_[*t] = *bag::kind_of(types[*t]);
    sensors_.push_back(Sensor::Imu);
    if (!topics_.cam0.empty()) sensors_.push_back(Sensor::Stereo);
    if (!topics_.sonar.empty()) sensors_.push_back(Sensor::Sonar);
  }
  ~BagReplay() override { join(); }

  const RigCalibration& rig() const override { return rig_; }
  std::vector<Sensor> sensors() const override { return sensors_; }
  void start(live::Runtime& rt) override {
    thread_ = std::thread([this, &rt] { run(rt); });
  }
  void join() override {
    if (thread_.joinable()) thread_.join();
  }
  bool finished() const override { return finished_; }
  TimeNs t0_ns() const override { return t0_ns_; }
  TimeNs t_end_ns() const override { return t_end_ns_; }

 private:
  void skipped(const std::string& topic, long long index, const std::string& why) {
    if (on_event_)
      on_event_(
          make_event(-1, EventKind::DataSkipped, Sensor::None, {},
                     o_.bag_path + ": " + topic + " message " + std::to_string(index) + ": " + why + ", skipped"));
  }

  void run(live::Runtime& rt) {
    std::vector<std::string> wanted;
    for (const auto& [t, k] : kinds_) wanted.push_back(t);
    const bool stereo = !topics_.cam0.empty() && !topics_.cam1.empty();
    bag::StereoPairer pairer(static_cast<TimeNs>(std::llround(o_.max_pair_offset_s * 1e9)));
    std::map<std::string, long long> index;
    std::map<std::string, TimeNs> last_t;
    int64_t wall0 = 0;
    bool stop = false;
    // Waits until the wall clock reaches sensor time t; false past --max-seconds.
    auto pace = [&](TimeNs t) {
      if (t0_ns_ < 0) {
        t0_ns_ = t;
        wall0 = live::Runtime::now_ns();
      }
      if (opt_.max_seconds > 0 && t > t0_ns_ + sec_to_ns(opt_.max_seconds)) return !(stop = true);
      const int64_t due = wall0 + static_cast<int64_t>(static_cast<double>(t - t0_ns_) / opt_.speed);
      std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)));
      t_end_ns_ = std::max<TimeNs>(t_end_ns_, t);
      return true;
    };
    const bag::StereoPairer::PairFn push_pair = [&](TimeNs t, cv::Mat& left, cv::Mat& right) {
      if (!pace(t)) return;
      StereoFrame f;
      f.t_ns = f.t_right_ns = t;
      f.left = left, f.right = right;
      f.left_path = topics_.cam0, f.right_path = topics_.cam1;
      rt.push_frame(std::move(f));
    };
    const bag::StereoPairer::UnpairedFn unpaired = [&](int cam, TimeNs t) {
      skipped(cam ? topics_.cam1 : topics_.cam0, -1, "image at " + std::to_string(t) + " ns has no partner");
    };
    rosbag::View view(bag_, rosbag::TopicQuery(wanted));
    std::vector<std::uint8_t> bytes;
    for (const rosbag::MessageInstance& mi : view) {
      if (stop) break;
      const std::string& topic = mi.getTopic();
      const long long i = index[topic]++;
      bag::DecodedMessage d;
      std::string why;
      if (!bag::decode_instance(mi, kinds_[topic], &bytes, &d, &why)) {
        skipped(topic, i, why);
        continue;
      }
      const ros::Time received = mi.getTime();
      const TimeNs t = (o_.use_bag_time || d.header_stamp_ns == 0)
                           ? static_cast<TimeNs>(received.sec) * 1000000000LL + received.nsec
                           : d.header_stamp_ns;
      auto it = last_t.find(topic);
      if (it != last_t.end() && t <= it->second) {
        skipped(topic, i, "stamp " + std::to_string(t) + " ns is not after the previous one");
        continue;
      }
      last_t[topic] = t;
      if (topic == topics_.imu) {
        d.imu.t_ns = t;
        if (pace(t)) rt.push_imu(d.imu);
      } else if (topic == topics_.depth) {  // with the IMU: neither is waited for apart
        d.pressure.t_ns = t;
        if (pace(t)) rt.push_pressure(d.pressure);
      } else if (topic == topics_.dvl) {
        d.dvl.t_ns = t;
        if (pace(t)) rt.push_dvl(d.dvl);
      } else if (topic == topics_.sonar) {
        d.scan.t_ns = t;
        d.scan.source = topic;
        if (pace(t)) rt.push_scan(std::move(d.scan));
      } else if (stereo) {
        pairer.add(topic == topics_.cam1 ? 1 : 0, t, d.image, push_pair, unpaired);
      } else if (pace(t)) {
        StereoFrame f;
        f.t_ns = f.t_right_ns = t;
        f.left = d.image;
        f.left_path = topic;
        rt.push_frame(std::move(f));
      }
    }
    for (Sensor s : sensors_) rt.source_done(s);
    finished_ = true;
  }

  BagImportOptions o_;
  RigCalibration rig_;
  live::ReplayOptions opt_;
  EventFn on_event_;
  rosbag::Bag bag_;
  BagTopicChoice topics_;
  std::map<std::string, bag::MessageKind> kinds_;
  std::vector<Sensor> sensors_;
  std::thread thread_;
  std::atomic<bool> finished_{false};
  std::atomic<TimeNs> t0_ns_{-1}, t_end_ns_{-1};
};

}  // namespace

std::unique_ptr<live::ReplaySource> open_bag_replay(const BagImportOptions& topics, const RigCalibration& rig,
                                                    const live::ReplayOptions& options, EventFn on_event) {
  return std::make_unique<BagReplay>(topics, rig, options, std::move(on_event));
}

#endif

}  // namespace viso
