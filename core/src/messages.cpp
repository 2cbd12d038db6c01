#include "viso/core/messages.h"

#include <opencv2/imgproc.hpp>

namespace viso {

void bgr_to_grey(const cv::Mat& in, cv::Mat* out) {
  cv::cvtColor(in, *out, in.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
}

}  // namespace viso
