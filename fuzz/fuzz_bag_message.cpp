// One ROS bag message on arbitrary bytes: the first byte picks the type (Imu, Image,
// CompressedImage, PointCloud2, FluidPressure, TwistWithCovarianceStamped), the rest is the serialised message. Decoded
// or refused with a reason; a decoded image within its caps, a decoded scan finite; never a crash.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "viso/tools/bag_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const auto kind = static_cast<viso::bag::MessageKind>(data[0] % 6);
  viso::bag::DecodedMessage d;
  std::string why;
  // Small caps keep each execution fast; the checks are the same code at any size.
  viso::bag::DecodeLimits limits;
  limits.max_side_px = 512;
  limits.max_pixels = 1 << 16;
  if (viso::bag::decode_message(kind, data + 1, size - 1, &d, &why, limits)) {
    if (!why.empty()) std::abort();
    if (kind == viso::bag::MessageKind::Imu && (!d.imu.gyro_radps.allFinite() || !d.imu.accel_mps2.allFinite()))
      std::abort();
    if ((kind == viso::bag::MessageKind::Image || kind == viso::bag::MessageKind::CompressedImage) &&
        (d.image.empty() || d.image.depth() != CV_8U || d.image.cols > limits.max_side_px ||
         d.image.rows > limits.max_side_px))
      std::abort();
    if (kind == viso::bag::MessageKind::FluidPressure && !(d.pressure.pressure_pa > 0.0)) std::abort();
    if (kind == viso::bag::MessageKind::Twist &&
        (!d.dvl.v_D_mps.allFinite() || d.dvl.v_D_mps.norm() > 20.0 || !(d.dvl.fom_mps >= 0.0) || d.dvl.has_beams))
      std::abort();
    for (const auto& p : d.scan.points_So_m)
      if (!p.allFinite()) std::abort();
  } else if (why.empty()) {
    std::abort();
  }
  return 0;
}
