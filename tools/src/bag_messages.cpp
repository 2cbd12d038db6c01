#include "viso/tools/bag_messages.h"

#ifdef VISO_HAVE_ROSBAG

#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <ros/serialization.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace viso::bag {
namespace {

TimeNs to_ns(const ros::Time& t) { return static_cast<TimeNs>(t.sec) * 1000000000LL + static_cast<TimeNs>(t.nsec); }

// Walks a serialised message: fixed fields skipped, every length checked against what remains.
class Layout {
 public:
  Layout(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  bool skip(std::size_t k) {
    if (!ok_ || k > n_ - i_) return ok_ = false;
    i_ += k;
    return true;
  }
  bool u32(std::uint32_t* v) {
    if (!ok_ || 4 > n_ - i_) return ok_ = false;
    std::memcpy(v, d_ + i_, 4);  // ROS serialises little-endian
    i_ += 4;
    return true;
  }
  // A string or a byte vector: a length, then that many bytes.
  bool bytes() {
    std::uint32_t len = 0;
    return u32(&len) && skip(len);
  }
  bool header() { return skip(12) && bytes(); }  // seq, stamp (sec, nsec), frame_id
  bool ok() const { return ok_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_, i_ = 0;
  bool ok_ = true;
};

bool layout_fits(MessageKind kind, const std::uint8_t* d, std::size_t n) {
  Layout l(d, n);
  switch (kind) {
    case MessageKind::Imu:
      // orientation (4), its covariance (9), angular velocity (3), covariance (9), linear
      // acceleration (3), covariance (9): float64 each.
      return l.header() && l.skip(std::size_t{8} * (4 + 9 + 3 + 9 + 3 + 9));
    case MessageKind::Image: return l.header() && l.skip(8) && l.bytes() && l.skip(1 + 4) && l.bytes();
    case MessageKind::CompressedImage: return l.header() && l.bytes() && l.bytes();
    case MessageKind::PointCloud2: {
      std::uint32_t fields = 0;
      if (!(l.header() && l.skip(8) && l.u32(&fields))) return false;
      for (std::uint32_t k = 0; k < fields; ++k)
        if (!(l.bytes() && l.skip(4 + 1 + 4))) return false;  // name, offset, datatype, count
      return l.skip(1 + 4 + 4) && l.bytes() && l.skip(1);
    }
    case MessageKind::FluidPressure: return l.header() && l.skip(8 + 8);              // fluid_pressure, variance
    case MessageKind::Twist: return l.header() && l.skip(std::size_t{8} * (6 + 36));  // twist, covariance
  }
  return false;
}

// Raw image -> 8-bit grey or BGR, as the dataset reader takes it.
bool image_to_mat(const sensor_msgs::Image& m, cv::Mat* out, std::string* why, const DecodeLimits& lim) {
  const std::string& e = m.encoding;
  int type = -1, code = -1;
  if (e == "mono8" || e == "8UC1") {
    type = CV_8UC1;
  } else if (e == "mono16" || e == "16UC1") {
    type = CV_16UC1;
  } else if (e == "bgr8" || e == "8UC3") {
    type = CV_8UC3;
  } else if (e == "rgb8") {
    type = CV_8UC3;
    code = cv::COLOR_RGB2BGR;
  } else if (e == "bgra8" || e == "8UC4") {
    type = CV_8UC4;
    code = cv::COLOR_BGRA2BGR;
  } else if (e == "rgba8") {
    type = CV_8UC4;
    code = cv::COLOR_RGBA2BGR;
  } else if (e == "bayer_rggb8" || e == "bayer_bggr8" || e == "bayer_gbrg8" || e == "bayer_grbg8") {
    // A colour camera's raw mosaic (ROS names its first two rows' pattern; OpenCV's codes name
    // the 2x2 block one pixel down and right, so RGGB is OpenCV's BG): demosaiced to BGR.
    type = CV_8UC1;
    code = e == "bayer_rggb8"   ? cv::COLOR_BayerBG2BGR
           : e == "bayer_bggr8" ? cv::COLOR_BayerRG2BGR
           : e == "bayer_gbrg8" ? cv::COLOR_BayerGR2BGR
                                : cv::COLOR_BayerGB2BGR;
  } else {
    *why = "unsupported image encoding '" + e +
           "' (mono8, mono16, bgr8, rgb8, bgra8, rgba8, bayer_rggb8, bayer_bggr8, bayer_gbrg8, bayer_grbg8)";
    return false;
  }
  const std::size_t elem = CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.width > static_cast<std::uint32_t>(lim.max_side_px) ||
      m.height > static_cast<std::uint32_t>(lim.max_side_px) ||
      static_cast<long long>(m.width) * m.height > lim.max_pixels || m.step < m.width * elem ||
      m.data.size() < static_cast<std::size_t>(m.step) * m.height) {
    *why = "image of " + std::to_string(m.width) + "x" + std::to_string(m.height) + " (step " + std::to_string(m.step) +
           ") does not match its " + std::to_string(m.data.size()) + " bytes";
    return false;
  }
  if (type == CV_16UC1 && m.is_bigendian) {
    *why = "big-endian 16-bit image";
    return false;
  }
  if (m.step % CV_ELEM_SIZE1(type) != 0) {  // a row must start on a whole channel value
    *why = "image step " + std::to_string(m.step) + " is not a multiple of its " + std::to_string(CV_ELEM_SIZE1(type)) +
           "-byte values";
    return false;
  }
  try {
    const cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), type,
                       const_cast<std::uint8_t*>(m.data.data()), m.step);
    if (type == CV_16UC1)
      view.convertTo(*out, CV_8U, 1.0 / 256.0);
    else if (code >= 0)
      cv::cvtColor(view, *out, code);
    else
      *out = view.clone();
  } catch (const cv::Exception& e) {
    *why = std::string("image cannot be converted (") + e.what() + ")";
    return false;
  }
  return true;
}

// Width and height from a PNG's IHDR or a JPEG's start-of-frame marker; false for other formats
// or a header that does not hold them.
bool compressed_size(const std::vector<std::uint8_t>& d, long long* w, long long* h, std::string* format) {
  auto be16 = [&](std::size_t i) { return (static_cast<long long>(d[i]) << 8) | d[i + 1]; };
  auto be32 = [&](std::size_t i) { return (be16(i) << 16) | be16(i + 2); };
  static const std::uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (d.size() >= 24 && std::memcmp(d.data(), png, 8) == 0 && std::memcmp(d.data() + 12, "IHDR", 4) == 0) {
    *format = "png", *w = be32(16), *h = be32(20);
    return true;
  }
  if (d.size() >= 4 && d[0] == 0xFF && d[1] == 0xD8) {
    *format = "jpeg";
    std::size_t i = 2;
    while (i + 4 <= d.size() && d[i] == 0xFF) {
      const std::uint8_t marker = d[i + 1];
      if (marker == 0xFF) {  // fill byte
        ++i;
        continue;
      }
      const long long len = be16(i + 2);
      const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (sof) {
        if (i + 9 > d.size()) return false;
        *h = be16(i + 5), *w = be16(i + 7);
        return true;
      }
      if (len < 2) return false;
      i += 2 + static_cast<std::size_t>(len);
    }
  }
  return false;
}

bool compressed_to_mat(const sensor_msgs::CompressedImage& m, cv::Mat* out, std::string* why, const DecodeLimits& lim) {
  long long w = 0, h = 0;
  std::string format;
  if (!compressed_size(m.data, &w, &h, &format)) {
    *why = "compressed image is neither PNG nor JPEG with a readable header (format '" + m.format + "', " +
           std::to_string(m.data.size()) + " bytes)";
    return false;
  }
  if (w < 1 || h < 1 || w > lim.max_side_px || h > lim.max_side_px || w * h > lim.max_pixels) {
    *why = format + " image of " + std::to_string(w) + "x" + std::to_string(h) + " is outside 1-" +
           std::to_string(lim.max_side_px) + " px a side or " + std::to_string(lim.max_pixels) + " px";
    return false;
  }
  cv::Mat raw;
  try {
    raw = cv::imdecode(m.data, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
  }
  if (raw.empty()) {
    *why = "cannot decode the compressed " + format + " image (" + std::to_string(m.data.size()) + " bytes)";
    return false;
  }
  if (raw.depth() == CV_16U) raw.convertTo(raw, CV_8U, 1.0 / 256.0);
  if (raw.channels() == 4) cv::cvtColor(raw, raw, cv::COLOR_BGRA2BGR);
  if (raw.channels() == 2 || raw.depth() != CV_8U) {
    *why = "compressed " + format + " image of an unsupported type";
    return false;
  }
  *out = raw;
  return true;
}

double field_value(const std::uint8_t* p, std::uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case sensor_msgs::PointField::UINT8: return *p;
    case sensor_msgs::PointField::INT16: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case sensor_msgs::PointField::UINT16: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case sensor_msgs::PointField::INT32: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case sensor_msgs::PointField::UINT32: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case sensor_msgs::PointField::FLOAT32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case sensor_msgs::PointField::FLOAT64: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    default: return std::nan("");
  }
}

int field_size(std::uint8_t datatype) {
  static const int sizes[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
  return datatype >= 1 && datatype <= 8 ? sizes[datatype] : 0;
}

// PointCloud2 (x y z and an optional intensity, any numeric type, little-endian) -> scan points.
bool cloud_to_scan(const sensor_msgs::PointCloud2& m, SonarScan* s, std::string* why) {
  const sensor_msgs::PointField* f[4] = {nullptr, nullptr, nullptr, nullptr};
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (const sensor_msgs::PointField& pf : m.fields)
    for (int k = 0; k < 4; ++k)
      if (pf.name == names[k]) f[k] = &pf;
  if (!f[0] || !f[1] || !f[2]) {
    *why = "point cloud without x, y and z fields";
    return false;
  }
  if (m.is_bigendian) {
    *why = "big-endian point cloud";
    return false;
  }
  for (int k = 0; k < 4; ++k) {
    if (!f[k]) continue;
    const int sz = field_size(f[k]->datatype);
    if (sz == 0 || static_cast<std::size_t>(f[k]->offset) + static_cast<std::size_t>(sz) > m.point_step) {
      *why = std::string("point field '") + names[k] + "' has an unknown type or lies outside the point";
      return false;
    }
  }
  if (static_cast<std::size_t>(m.point_step) * m.width > m.row_step ||
      m.data.size() < static_cast<std::size_t>(m.row_step) * m.height) {
    *why = "point cloud of " + std::to_string(m.width) + "x" + std::to_string(m.height) +
           " points does not match its " + std::to_string(m.data.size()) + " bytes";
    return false;
  }
  s->points_So_m.clear();
  s->intensity.clear();
  if (m.width == 0) return true;  // no returns (and a height of billions would loop for nothing)
  for (std::uint32_t r = 0; r < m.height; ++r) {
    for (std::uint32_t c = 0; c < m.width; ++c) {
      const std::uint8_t* p =
          m.data.data() + static_cast<std::size_t>(r) * m.row_step + static_cast<std::size_t>(c) * m.point_step;
      const Eigen::Vector3f xyz(static_cast<float>(field_value(p + f[0]->offset, f[0]->datatype)),
                                static_cast<float>(field_value(p + f[1]->offset, f[1]->datatype)),
                                static_cast<float>(field_value(p + f[2]->offset, f[2]->datatype)));
      if (!xyz.allFinite()) continue;  // organised clouds mark missing returns with NaN
      s->points_So_m.push_back(xyz);
      s->intensity.push_back(f[3] ? static_cast<float>(field_value(p + f[3]->offset, f[3]->datatype)) : 0.0f);
    }
  }
  return true;
}

template <class M>
bool deserialize(const std::uint8_t* data, std::size_t n, M* m, std::string* why) {
  try {
    ros::serialization::IStream s(const_cast<std::uint8_t*>(data), static_cast<std::uint32_t>(n));
    ros::serialization::deserialize(s, *m);
    return true;
  } catch (const std::exception& e) {
    *why = std::string("cannot be read (") + e.what() + ")";
    return false;
  }
}

}  // namespace

void StereoPairer::add(int cam, TimeNs t_ns, cv::Mat image, const PairFn& on_pair, const UnpairedFn& on_unpaired) {
  pending_[cam != 0 ? 1 : 0].push_back({t_ns, std::move(image)});
  while (!pending_[0].empty() && !pending_[1].empty()) {
    Pending& a = pending_[0].front();
    Pending& b = pending_[1].front();
    if (std::llabs(a.t_ns - b.t_ns) <= max_offset_ns_) {
      on_pair(a.t_ns, a.image, b.image);
      pending_[0].pop_front();
      pending_[1].pop_front();
      continue;
    }
    const int older = a.t_ns < b.t_ns ? 0 : 1;
    on_unpaired(older, pending_[older].front().t_ns);
    pending_[older].pop_front();
  }
}

void StereoPairer::flush(long long* left_dropped, long long* right_dropped) {
  *left_dropped = static_cast<long long>(pending_[0].size());
  *right_dropped = static_cast<long long>(pending_[1].size());
  pending_[0].clear();
  pending_[1].clear();
}

std::optional<MessageKind> kind_of(const std::string& datatype) {
  if (datatype == "sensor_msgs/Imu") return MessageKind::Imu;
  if (datatype == "sensor_msgs/Image") return MessageKind::Image;
  if (datatype == "sensor_msgs/CompressedImage") return MessageKind::CompressedImage;
  if (datatype == "sensor_msgs/PointCloud2") return MessageKind::PointCloud2;
  if (datatype == "sensor_msgs/FluidPressure") return MessageKind::FluidPressure;
  if (datatype == "geometry_msgs/TwistWithCovarianceStamped") return MessageKind::Twist;
  return std::nullopt;
}

bool decode_message(MessageKind kind, const std::uint8_t* data, std::size_t n, DecodedMessage* out, std::string* why,
                    const DecodeLimits& limits) {
  if (n > 0xFFFFFFFFu || !layout_fits(kind, data, n)) {
    *why = "cannot be read (" + std::to_string(n) + " bytes do not hold the message its type describes)";
    return false;
  }
  switch (kind) {
    case MessageKind::Imu: {
      sensor_msgs::Imu m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      out->imu.t_ns = out->header_stamp_ns;
      out->imu.gyro_radps = Vec3(m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z);
      out->imu.accel_mps2 = Vec3(m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z);
      out->imu_has_gyro = m.angular_velocity_covariance[0] != -1.0;
      out->imu_has_accel = m.linear_acceleration_covariance[0] != -1.0;
      if (!out->imu.gyro_radps.allFinite() || !out->imu.accel_mps2.allFinite()) {
        *why = "non-finite IMU sample";
        return false;
      }
      return true;
    }
    case MessageKind::Image: {
      sensor_msgs::Image m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      return image_to_mat(m, &out->image, why, limits);
    }
    case MessageKind::CompressedImage: {
      sensor_msgs::CompressedImage m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      return compressed_to_mat(m, &out->image, why, limits);
    }
    case MessageKind::PointCloud2: {
      sensor_msgs::PointCloud2 m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      out->scan.t_ns = out->header_stamp_ns;
      return cloud_to_scan(m, &out->scan, why);
    }
    case MessageKind::FluidPressure: {
      sensor_msgs::FluidPressure m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      out->pressure = {out->header_stamp_ns, m.fluid_pressure, 0.0};
      // ROS's unit is the pascal; a gauge pressure (0 at the surface) or millibars would be a
      // depth error of metres, so only an absolute pressure in pascals is taken.
      if (!(std::isfinite(m.fluid_pressure) && m.fluid_pressure > 2e4 && m.fluid_pressure < 1e8)) {
        *why = "fluid_pressure " + std::to_string(m.fluid_pressure) +
               " is not an absolute pressure in Pa (2e4-1e8; ROS's unit is the pascal)";
        return false;
      }
      return true;
    }
    case MessageKind::Twist: {
      geometry_msgs::TwistWithCovarianceStamped m;
      if (!deserialize(data, n, &m, why)) return false;
      out->header_stamp_ns = to_ns(m.header.stamp);
      DvlSample& d = out->dvl;
      d = DvlSample{};
      d.t_ns = out->header_stamp_ns;
      const auto& v = m.twist.twist.linear;
      const auto& c = m.twist.covariance;
      d.valid = c[0] != -1.0;
      if (d.valid) {
        d.v_D_mps = Vec3(v.x, v.y, v.z);
        if (!d.v_D_mps.allFinite() || d.v_D_mps.norm() > 20.0) {
          *why = "twist linear velocity not finite or over 20 m/s";
          return false;
        }
        const double var = std::max({c[0], c[7], c[14]});
        if (std::isfinite(var) && var > 0.0 && c[0] >= 0.0 && c[7] >= 0.0 && c[14] >= 0.0) d.fom_mps = std::sqrt(var);
      }
      return true;
    }
  }
  *why = "unknown message kind";
  return false;
}

}  // namespace viso::bag

#endif  // VISO_HAVE_ROSBAG
