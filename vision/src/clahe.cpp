#include "viso/vision/clahe.h"

#include <opencv2/core.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace viso::vision {
namespace {

constexpr int kBins = 256;
using v4i = std::int32_t __attribute__((vector_size(16)));
using v4u = std::uint32_t __attribute__((vector_size(16)));
using v4f = float __attribute__((vector_size(16)));
using v4s = std::int16_t __attribute__((vector_size(8)));
using v8s = std::int16_t __attribute__((vector_size(16)));
using v8u8 = std::uint8_t __attribute__((vector_size(8)));

// Tile-centre coordinate of pixel i for tiles of `size` pixels, as cv::CLAHE computes it:
// f = i / size - 0.5, the pair (floor f, floor f + 1) and the weight f - floor f of the second.
struct Centre {
  int first;      // floor f (may be -1)
  float weight;   // f - floor f
};
Centre centre(int i, float inv_size) {
  const float f = static_cast<float>(i) * inv_size - 0.5f;
  const int a = static_cast<int>(std::floor(f));
  return {a, f - static_cast<float>(a)};
}
}  // namespace

Clahe::Clahe(double clip_limit, int tiles_x, int tiles_y)
    : clip_limit_(clip_limit), tiles_x_(tiles_x), tiles_y_(tiles_y) {
  if (!(clip_limit > 0.0) || tiles_x < 1 || tiles_y < 1)
    throw std::invalid_argument("CLAHE: clip limit must be > 0 and tile counts >= 1");
}

void Clahe::tile_maps(const cv::Mat& src, int tile_w, int tile_h) {
  const int area = tile_w * tile_h;
  // cv::CLAHE: the clip limit in counts, at least 1.
  const int clip = std::max(static_cast<int>(clip_limit_ * area / kBins), 1);
  const float scale = static_cast<float>(kBins - 1) / static_cast<float>(area);
  maps_.resize(static_cast<size_t>(tiles_x_) * tiles_y_ * kBins);
  std::uint32_t h4[4][kBins];  // four interleaved histograms: no store-to-load chain per pixel
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      std::memset(h4, 0, sizeof(h4));
      for (int y = ty * tile_h; y < (ty + 1) * tile_h; ++y) {
        const std::uint8_t* p = src.ptr<std::uint8_t>(y) + tx * tile_w;
        int x = 0;
        for (; x + 4 <= tile_w; x += 4) {
          ++h4[0][p[x]];
          ++h4[1][p[x + 1]];
          ++h4[2][p[x + 2]];
          ++h4[3][p[x + 3]];
        }
        for (; x < tile_w; ++x) ++h4[0][p[x]];
      }
      int hist[kBins];
      int clipped = 0;
      for (int i = 0; i < kBins; ++i) {
        hist[i] = static_cast<int>(h4[0][i] + h4[1][i] + h4[2][i] + h4[3][i]);
        if (hist[i] > clip) {
          clipped += hist[i] - clip;
          hist[i] = clip;
        }
      }
      // Redistribute the excess: evenly, then the remainder one count per step (cv::CLAHE).
      const int batch = clipped / kBins;
      int residual = clipped - batch * kBins;
      for (int i = 0; i < kBins; ++i) hist[i] += batch;
      if (residual > 0) {
        const int step = std::max(kBins / residual, 1);
        for (int i = 0; i < kBins && residual > 0; i += step, --residual) ++hist[i];
      }
      std::uint8_t* map = &maps_[(static_cast<size_t>(ty) * tiles_x_ + tx) * kBins];
      int sum = 0;
      for (int i = 0; i < kBins; ++i) {
        sum += hist[i];
        map[i] = cv::saturate_cast<std::uint8_t>(static_cast<float>(sum) * scale);
      }
    }
  }
}

void Clahe::apply(const cv::Mat& in, cv::Mat* out) {
  if (in.empty() || in.type() != CV_8UC1)
    throw std::invalid_argument("CLAHE: expected a non-empty 8-bit single-channel image");
  if (in.cols < tiles_x_ || in.rows < tiles_y_)
    throw std::invalid_argument("CLAHE: image smaller than the tile grid");
  const cv::Mat* src = &in;
  if (out->data == in.data) {  // in place: keep the input
    in.copyTo(copy_);
    src = &copy_;
  }
  const int W = src->cols, H = src->rows;
  // Histograms over the image padded (by reflection) to a whole number of tiles, as cv::CLAHE.
  const cv::Mat* hist_src = src;
  if (W % tiles_x_ != 0 || H % tiles_y_ != 0) {
    cv::copyMakeBorder(*src, padded_, 0, (tiles_y_ - H % tiles_y_) % tiles_y_, 0,
                       (tiles_x_ - W % tiles_x_) % tiles_x_, cv::BORDER_REFLECT_101);
    hist_src = &padded_;
  }
  const int tile_w = hist_src->cols / tiles_x_, tile_h = hist_src->rows / tiles_y_;
  tile_maps(*hist_src, tile_w, tile_h);

  // Columns: pair index s = floor f + 1 in [0, tiles_x] (tile columns max(s-1,0), min(s,tx-1));
  // span_end_[s] is one past the last column of pair s (columns are in pair order).
  const float inv_w = 1.0f / static_cast<float>(tile_w), inv_h = 1.0f / static_cast<float>(tile_h);
  wx_.resize(W);
  span_end_.assign(tiles_x_ + 1, 0);
  for (int x = 0; x < W; ++x) {
    const Centre c = centre(x, inv_w);
    const bool inner = c.first >= 0 && c.first < tiles_x_ - 1;  // else both maps are the same
    wx_[x] = inner ? c.weight : 0.0f;
    const int s = std::clamp(c.first + 1, 0, tiles_x_);
    span_end_[s] = x + 1;
  }
  for (int s = 1; s <= tiles_x_; ++s) span_end_[s] = std::max(span_end_[s], span_end_[s - 1]);

  out->create(H, W, CV_8UC1);
  q_.resize(W);
  packed_.resize(static_cast<size_t>(tiles_x_ + 1) * kBins);
  int band = -2;
  for (int y = 0; y < H; ++y) {
    const Centre c = centre(y, inv_h);
    const bool inner = c.first >= 0 && c.first < tiles_y_ - 1;
    const float wy = inner ? c.weight : 0.0f;
    if (c.first != band) {
      // Pack, per grey level, the maps of the four tiles around this band and each column pair:
      // bytes (top-left, top-right, bottom-left, bottom-right).
      band = c.first;
      const int r1 = std::clamp(band, 0, tiles_y_ - 1), r2 = std::clamp(band + 1, 0, tiles_y_ - 1);
      for (int s = 0; s <= tiles_x_; ++s) {
        const int c1 = std::max(s - 1, 0), c2 = std::min(s, tiles_x_ - 1);
        const std::uint8_t* tl = &maps_[(static_cast<size_t>(r1) * tiles_x_ + c1) * kBins];
        const std::uint8_t* tr = &maps_[(static_cast<size_t>(r1) * tiles_x_ + c2) * kBins];
        const std::uint8_t* bl = &maps_[(static_cast<size_t>(r2) * tiles_x_ + c1) * kBins];
        const std::uint8_t* br = &maps_[(static_cast<size_t>(r2) * tiles_x_ + c2) * kBins];
        std::uint32_t* t = &packed_[static_cast<size_t>(s) * kBins];
        for (int v = 0; v < kBins; ++v)
          t[v] = std::uint32_t{tl[v]} | std::uint32_t{tr[v]} << 8 | std::uint32_t{bl[v]} << 16 |
                 std::uint32_t{br[v]} << 24;
      }
    }
    const std::uint8_t* s_row = src->ptr<std::uint8_t>(y);
    std::uint8_t* d_row = out->ptr<std::uint8_t>(y);
    // Gather: the packed maps of each pixel's grey level (its column pair's table).
    std::uint32_t* q_row = q_.data();
    for (int s = 0, x = 0; s <= tiles_x_; ++s) {
      const std::uint32_t* t = &packed_[static_cast<size_t>(s) * kBins];
      for (const int end = span_end_[s]; x < end; ++x) q_row[x] = t[s_row[x]];
    }
    // Blend, 8 pixels at a time in single precision, in cv::CLAHE's order of operations:
    // result = top (1 - wy) + bottom wy, top = tl (1 - wx) + tr wx, bottom = bl (1 - wx) + br wx.
    const v4f wy_v = {wy, wy, wy, wy}, wy1_v = {1.0f - wy, 1.0f - wy, 1.0f - wy, 1.0f - wy};
    const v4f one = {1.0f, 1.0f, 1.0f, 1.0f}, half = {0.5f, 0.5f, 0.5f, 0.5f};
    const v4u byte = {255u, 255u, 255u, 255u};
    auto blend4 = [&](int x) {
      v4u q;
      v4f wx;
      std::memcpy(&q, q_row + x, sizeof(q));
      std::memcpy(&wx, &wx_[x], sizeof(wx));
      const v4f tl = __builtin_convertvector(__builtin_convertvector(q & byte, v4i), v4f);
      const v4f tr = __builtin_convertvector(__builtin_convertvector((q >> 8) & byte, v4i), v4f);
      const v4f bl = __builtin_convertvector(__builtin_convertvector((q >> 16) & byte, v4i), v4f);
      const v4f br = __builtin_convertvector(__builtin_convertvector(q >> 24, v4i), v4f);
      const v4f top = tl * (one - wx) + tr * wx, bottom = bl * (one - wx) + br * wx;
      return __builtin_convertvector(top * wy1_v + bottom * wy_v + half, v4i);  // >= 0: truncation rounds
    };
    int x = 0;
    for (; x + 8 <= W; x += 8) {
      const v4i a = blend4(x), b = blend4(x + 4);
      const v8s ab = __builtin_shufflevector(__builtin_convertvector(a, v4s), __builtin_convertvector(b, v4s), 0, 1, 2,
                                             3, 4, 5, 6, 7);
      const v8u8 bytes = __builtin_convertvector(ab, v8u8);
      std::memcpy(d_row + x, &bytes, sizeof(bytes));
    }
    for (; x < W; ++x) {
      const std::uint32_t q = q_row[x];
      const float tl = q & 255u, tr = (q >> 8) & 255u, bl = (q >> 16) & 255u, br = q >> 24;
      const float top = tl * (1.0f - wx_[x]) + tr * wx_[x], bottom = bl * (1.0f - wx_[x]) + br * wx_[x];
      d_row[x] = static_cast<std::uint8_t>(static_cast<int>(top * (1.0f - wy) + bottom * wy + 0.5f));
    }
  }
}

}  // namespace viso::vision
