#include "viso/sim/noise_table.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace viso::sim {
namespace {
std::array<float, 4096> make_table() {
  std::array<float, 4096> t{};
  for (int i = 0; i < 4096; ++i) {
    const double p = (i + 0.5) / 4096.0;
    double lo = -8, hi = 8;  // bisection on the normal CDF
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    t[i] = static_cast<float>(0.5 * (lo + hi));
  }
  return t;
}
}  // namespace

const float* normal_table() {
  static const std::array<float, 4096> table = make_table();  // immutable after first use
  return table.data();
}

void add_pixel_noise(cv::Mat* img, std::uint64_t seed, float read_sigma, float shot) {
  if (read_sigma <= 0.f && shot <= 0.f) return;
  const float* N = normal_table();
  const int ch = img->channels();
  float sd_lut[256];
  for (int v = 0; v < 256; ++v) sd_lut[v] = std::sqrt(read_sigma * read_sigma + shot * v);
  for (int r = 0; r < img->rows; ++r) {
    unsigned char* p = img->ptr<unsigned char>(r);
    for (int u = 0; u < img->cols; ++u) {
      std::uint64_t h = splitmix64(seed ^ (static_cast<std::uint64_t>(r) << 32 | static_cast<std::uint64_t>(u)));
      for (int c = 0; c < ch; ++c, h >>= 12) {
        unsigned char& x = p[u * ch + c];
        const float y = x + sd_lut[x] * N[h & 4095] + 0.5f;
        x = static_cast<unsigned char>(std::clamp(y, 0.f, 255.f));
      }
    }
  }
}

}  // namespace viso::sim
