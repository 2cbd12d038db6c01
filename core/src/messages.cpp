#include "viso/core/messages.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace viso {

void bgr_to_grey(const cv::Mat& in, cv::Mat* out) {
  cv::cvtColor(in, *out, in.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
}

std::string image_format_problem(const cv::Mat& img, const CameraIntrinsics& cam) {
  if (img.depth() != CV_8U || (img.channels() != 1 && img.channels() != 3 && img.channels() != 4))
    return "image is not 8-bit grey or colour (" + std::to_string(8 * img.elemSize1()) + "-bit, " +
           std::to_string(img.channels()) + " channels)";
  if (img.cols != cam.width || img.rows != cam.height)
    return "image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + " but the calibration says " +
           std::to_string(cam.width) + "x" + std::to_string(cam.height);
  return "";
}

Vec3 dvl_beam_direction_D(int beam, double beam_angle_deg) {
  const double a = beam_angle_deg * M_PI / 180.0, phi = (45.0 + 90.0 * beam) * M_PI / 180.0;
  return Vec3(std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi), std::cos(a));
}

}  // namespace viso
