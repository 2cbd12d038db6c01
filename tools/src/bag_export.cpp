#include "viso/tools/bag_export.h"

#include "viso/core/errors.h"

#ifdef VISO_HAVE_ROSBAG
#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "viso/io/dataset.h"
#endif

namespace viso {

#ifndef VISO_HAVE_ROSBAG

BagExportResult export_bag(const BagExportOptions& o, const std::function<void(double)>&) {
  throw InputError(o.bag_path +
                   ": this build has no ROS bag support (install librosbag-storage-dev and libsensor-msgs-dev, then "
                   "configure and build again)");
}

#else

namespace {

ros::Time ros_time(TimeNs t) {
  return ros::Time(static_cast<std::uint32_t>(t / 1000000000LL), static_cast<std::uint32_t>(t % 1000000000LL));
}

sensor_msgs::Image raw_image(const cv::Mat& im, const ros::Time& t, const char* frame) {
  sensor_msgs::Image m;
  m.header.stamp = t;
  m.header.frame_id = frame;
  m.height = static_cast<std::uint32_t>(im.rows);
  m.width = static_cast<std::uint32_t>(im.cols);
  m.encoding = im.channels() == 1 ? "mono8" : "bgr8";
  m.step = static_cast<std::uint32_t>(im.cols * im.elemSize());
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  for (int r = 0; r < im.rows; ++r) std::memcpy(&m.data[static_cast<std::size_t>(r) * m.step], im.ptr(r), m.step);
  return m;
}

}  // namespace

BagExportResult export_bag(const BagExportOptions& o, const std::function<void(double)>& progress) {
  DatasetReaderOptions ro;
  ro.use_depth = true;
  ro.use_dvl = true;
  DatasetReader reader(o.seq_dir, ro);
  rosbag::Bag bag;
  try {
    bag.open(o.bag_path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw InputError(o.bag_path + ": cannot write a bag (" + e.what() + ")");
  }
  if (o.compression == "bz2")
    bag.setCompression(rosbag::compression::BZ2);
  else if (o.compression == "lz4")
    bag.setCompression(rosbag::compression::LZ4);
  else if (o.compression != "none")
    throw InputError("export-bag: --compression must be none, bz2 or lz4, got '" + o.compression + "'");
  BagExportResult res;
  const double frames = std::max<double>(1.0, static_cast<double>(reader.cam0_index().size()));
  Measurement meas;
  while (reader.next(&meas)) {
    const ros::Time t = ros_time(timestamp_of(meas));
    if (const auto* s = std::get_if<ImuSample>(&meas)) {
      sensor_msgs::Imu m;
      m.header.stamp = t;
      m.header.frame_id = "imu0";
      m.orientation_covariance[0] = -1.0;  // no orientation
      m.angular_velocity.x = s->gyro_radps.x(), m.angular_velocity.y = s->gyro_radps.y();
      m.angular_velocity.z = s->gyro_radps.z();
      m.linear_acceleration.x = s->accel_mps2.x(), m.linear_acceleration.y = s->accel_mps2.y();
      m.linear_acceleration.z = s->accel_mps2.z();
      bag.write("/imu0", t, m);
      ++res.imu;
    } else if (const auto* f = std::get_if<StereoFrame>(&meas)) {
      const cv::Mat* images[2] = {&f->left, &f->right};
      for (int c = 0; c < 2; ++c) {
        if (images[c]->empty()) continue;
        const char* frame = c ? "cam1" : "cam0";
        const std::string topic = std::string("/") + frame + "/image_raw";
        if (o.compressed_images) {
          sensor_msgs::CompressedImage m;
          m.header.stamp = t;
          m.header.frame_id = frame;
          m.format = std::string(images[c]->channels() == 1 ? "mono8" : "bgr8") + "; png compressed";
          cv::imencode(".png", *images[c], m.data, {cv::IMWRITE_PNG_COMPRESSION, 1});
          bag.write(topic + "/compressed", t, m);
        } else {
          bag.write(topic, t, raw_image(*images[c], t, frame));
        }
      }
      ++res.stereo_frames;
      if (progress && res.stereo_frames % 20 == 0) progress(static_cast<double>(res.stereo_frames) / frames);
    } else if (const auto* s = std::get_if<SonarScan>(&meas)) {
      sensor_msgs::PointCloud2 m;
      m.header.stamp = t;
      m.header.frame_id = "sonar0";
      m.height = 1;
      m.width = static_cast<std::uint32_t>(s->points_So_m.size());
      const char* names[4] = {"x", "y", "z", "intensity"};
      for (std::uint32_t k = 0; k < 4; ++k) {
        sensor_msgs::PointField pf;
        pf.name = names[k], pf.offset = 4 * k, pf.datatype = sensor_msgs::PointField::FLOAT32, pf.count = 1;
        m.fields.push_back(pf);
      }
      m.is_bigendian = false;
      m.point_step = 16;
      m.row_step = 16 * m.width;
      m.is_dense = true;
      m.data.resize(m.row_step);
      for (std::size_t i = 0; i < s->points_So_m.size(); ++i) {
        const float intensity = i < s->intensity.size() ? s->intensity[i] : 0.0f;
        std::memcpy(&m.data[16 * i], s->points_So_m[i].data(), 12);
        std::memcpy(&m.data[16 * i + 12], &intensity, 4);
      }
      bag.write("/sonar0/points", t, m);
      ++res.scans;
    } else if (const auto* p = std::get_if<PressureSample>(&meas)) {
      sensor_msgs::FluidPressure m;
      m.header.stamp = t;
      m.header.frame_id = "depth0";
      m.fluid_pressure = p->pressure_pa;
      const double sigma = reader.rig().depth0->pressure->noise_pa;
      m.variance = sigma * sigma;
      bag.write("/depth0/pressure", t, m);
      ++res.pressure;
    } else if (const auto* d = std::get_if<DvlSample>(&meas)) {
      geometry_msgs::TwistWithCovarianceStamped m;
      m.header.stamp = t;
      m.header.frame_id = "dvl0";
      m.twist.covariance[21] = -1.0;  // no angular velocity
      if (d->valid) {
        m.twist.twist.linear.x = d->v_D_mps.x(), m.twist.twist.linear.y = d->v_D_mps.y();
        m.twist.twist.linear.z = d->v_D_mps.z();
        const double sigma = d->fom_mps > 0.0 ? d->fom_mps : reader.rig().dvl0->dvl->beam_sigma_m_s;
        for (int k = 0; k < 3; ++k) m.twist.covariance[static_cast<std::size_t>(7 * k)] = sigma * sigma;
      } else {
        m.twist.covariance[0] = -1.0;  // no velocity: no bottom lock
      }
      bag.write("/dvl0/twist", t, m);
      ++res.dvl;
    }
  }
  bag.close();
  if (progress) progress(1.0);
  return res;
}

#endif

}  // namespace viso
