#pragma once
// One ROS 1 message's serialised bytes (a bag's message data record) to a measurement, for
// `viso import-bag` and `viso live --replay REC.bag`: sensor_msgs/Imu, Image, CompressedImage
// (PNG or JPEG), PointCloud2, FluidPressure and geometry_msgs/TwistWithCovarianceStamped (a DVL's
// velocity; docs/data_formats.md, "ROS bags").
//
// A bag is untrusted input: before anything is deserialised, the message's layout is walked and
// every length field checked against the bytes that remain (roscpp's deserialiser sizes a vector
// from its length field before it checks the stream), and a compressed image's width and height
// are read from its header and capped before it is decoded. Built only with ROS bag support.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "viso/core/messages.h"

namespace viso::bag {

enum class MessageKind { Imu, Image, CompressedImage, PointCloud2, FluidPressure, Twist };

// The kind of a ROS type name ("sensor_msgs/Imu"), or none.
std::optional<MessageKind> kind_of(const std::string& datatype);

struct DecodedMessage {
  TimeNs header_stamp_ns = 0;  // 0 when the header has none
  ImuSample imu;               // Imu (t_ns is the header stamp)
  // Imu: false where the message marks the field absent (its covariance[0] = -1, the ROS
  // convention), as a driver that splits gyroscope and accelerometer over two topics does.
  bool imu_has_gyro = true, imu_has_accel = true;
  cv::Mat image;   // Image, CompressedImage: 8-bit grey or BGR
  SonarScan scan;  // PointCloud2: finite points (t_ns is the header stamp)
  // FluidPressure: absolute pressure [Pa] > 0 (t_ns is the header stamp; the message has no
  // temperature: 0).
  PressureSample pressure;
  // TwistWithCovarianceStamped: a velocity-only DVL ping (no beams) in the DVL's frame; invalid
  // (no bottom lock) when covariance[0] is -1, the ROS mark of an absent field; fom the largest
  // linear sigma of the covariance (0 when it gives none).
  DvlSample dvl;
};

// The largest image decoded (raw, or compressed: from its header, before decoding).
struct DecodeLimits {
  int max_side_px = 16384;
  long long max_pixels = 1LL << 26;  // 64 Mpx
};

// False, with why in words, for a message whose bytes do not hold its type, or whose content is
// not usable (an unsupported encoding, a cloud without x y z, a non-finite IMU sample, a pressure
// that is not a finite positive absolute one, a twist not finite or over 20 m/s).
bool decode_message(MessageKind kind, const std::uint8_t* data, std::size_t n, DecodedMessage* out, std::string* why,
                    const DecodeLimits& limits = {});

// cam0 and cam1 images, arriving separately, paired by stamp: the oldest two within max_offset_ns
// make a pair (with cam0's stamp, as EuRoC lists one stamp per pair); an older image with no
// partner within it is given up.
class StereoPairer {
 public:
  using PairFn = std::function<void(TimeNs t_ns, cv::Mat& left, cv::Mat& right)>;
  using UnpairedFn = std::function<void(int cam, TimeNs t_ns)>;
  explicit StereoPairer(TimeNs max_offset_ns) : max_offset_ns_(max_offset_ns) {}
  void add(int cam, TimeNs t_ns, cv::Mat image, const PairFn& on_pair, const UnpairedFn& on_unpaired);
  // Gives up what still waits (the end of the recording): the counts per camera.
  void flush(long long* left_dropped, long long* right_dropped);

 private:
  struct Pending {
    TimeNs t_ns;
    cv::Mat image;
  };
  TimeNs max_offset_ns_;
  std::deque<Pending> pending_[2];
};

}  // namespace viso::bag
