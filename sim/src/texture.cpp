#include "viso/sim/texture.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace viso::sim {
namespace {

inline std::uint32_t hash3(std::uint32_t x, std::uint32_t y, std::uint32_t s) {
  std::uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ s * 0xcb1ab31fu;
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  h *= 0x297a2d39u;
  h ^= h >> 15;
  return h;
}

inline float lattice(int ix, int iy, int period, std::uint32_t seed) {
  const int px = ((ix % period) + period) % period, py = ((iy % period) + period) % period;
  return static_cast<float>(hash3(px, py, seed) & 0xffffff) / 16777215.0f;
}

inline float smooth(float t) { return t * t * t * (t * (t * 6.f - 15.f) + 10.f); }

float value_noise(float x, float y, int period, std::uint32_t seed) {
  const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
  const float fx = smooth(x - ix), fy = smooth(y - iy);
  const float a = lattice(ix, iy, period, seed), b = lattice(ix + 1, iy, period, seed);
  const float c = lattice(ix, iy + 1, period, seed), d = lattice(ix + 1, iy + 1, period, seed);
  return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy;
}

}  // namespace

float fbm_tileable(float x, float y, int period, int octaves, std::uint32_t seed) {
  float sum = 0.f, amp = 0.5f, norm = 0.f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(x, y, period, seed + 101u * o);
    norm += amp;
    x *= 2.f, y *= 2.f, period *= 2, amp *= 0.55f;
  }
  return sum / norm;
}

Texture::Texture(const MaterialSpec& s, int size, double texel_m)
    : texel_m_(texel_m), macro_strength_(s.macro_strength) {
  Level L0;
  L0.size = size;
  L0.texels.resize(static_cast<size_t>(size) * size);
  const int cells = std::max(1, static_cast<int>(s.fbm_cells));
  // Two-colour fbm: large blotches with detail down to a few texels.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float fx = static_cast<float>(x) / size * cells, fy = static_cast<float>(y) / size * cells;
      float f = fbm_tileable(fx, fy, cells, 7, s.seed);
      f = std::clamp(0.5f + (f - 0.5f) * 2.2f * s.contrast, 0.f, 1.f);
      const float fine = fbm_tileable(fx * 16, fy * 16, cells * 16, 2, s.seed + 7u);
      const Rgb c = s.color_a + (s.color_b - s.color_a) * f;
      L0.texels[static_cast<size_t>(y) * size + x] = c * (0.8f + 0.4f * fine);
    }
  // Spots (pebbles, stains): discs with soft edges, wrapped at the tile border.
  std::mt19937 rng(s.seed * 7919u + 13u);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int n_spots = static_cast<int>(s.spot_density);
  for (int i = 0; i < n_spots; ++i) {
    const float cx = U(rng) * size, cy = U(rng) * size;
    const float r = 1.0f + U(rng) * (s.spot_radius_tx - 1.0f);
    const float shade = 0.6f + 0.8f * U(rng);
    const Rgb col = (s.spot_color * shade).cwiseMin(1.f);
    const int R = static_cast<int>(std::ceil(r + 1));
    for (int dy = -R; dy <= R; ++dy)
      for (int dx = -R; dx <= R; ++dx) {
        const float d = std::sqrt(static_cast<float>(dx * dx + dy * dy));
        const float w = std::clamp(r + 0.5f - d, 0.f, 1.f);
        if (w <= 0.f) continue;
        const int x = ((static_cast<int>(cx) + dx) % size + size) % size;
        const int y = ((static_cast<int>(cy) + dy) % size + size) % size;
        Rgb& t = L0.texels[static_cast<size_t>(y) * size + x];
        t = t * (1 - w) + col * w;
      }
  }
  if (s.grid_period_m > 0.f) {
    const double tile_m = size * texel_m;
    const int lines = std::max(1, static_cast<int>(std::lround(tile_m / s.grid_period_m)));
    const float period_tx = static_cast<float>(size) / lines;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const float gx = std::fmod(static_cast<float>(x), period_tx), gy = std::fmod(static_cast<float>(y), period_tx);
        if (gx < 2.0f || gy < 2.0f) L0.texels[static_cast<size_t>(y) * size + x] = s.grid_color;
      }
  }
  levels_.push_back(std::move(L0));
  while (levels_.back().size > 1) {
    const Level& P = levels_.back();
    Level L;
    L.size = P.size / 2;
    L.texels.resize(static_cast<size_t>(L.size) * L.size);
    for (int y = 0; y < L.size; ++y)
      for (int x = 0; x < L.size; ++x) {
        const size_t i = static_cast<size_t>(2 * y) * P.size + 2 * x;
        L.texels[static_cast<size_t>(y) * L.size + x] =
            0.25f * (P.texels[i] + P.texels[i + 1] + P.texels[i + P.size] + P.texels[i + P.size + 1]);
      }
    levels_.push_back(std::move(L));
  }
  macro_.resize(128 * 128);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x)
      macro_[y * 128 + x] = fbm_tileable(x / 16.f, y / 16.f, 8, 4, s.seed + 991u) * 2.f - 1.f;
}

Rgb Texture::bilinear(const Level& L, double x, double y) const {
  const int n = L.size;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  const int x0 = static_cast<int>(fx) & (n - 1), y0 = static_cast<int>(fy) & (n - 1);
  const int x1 = (x0 + 1) & (n - 1), y1 = (y0 + 1) & (n - 1);
  const Rgb* t = L.texels.data();
  const Rgb top = t[y0 * n + x0] * (1 - ax) + t[y0 * n + x1] * ax;
  const Rgb bot = t[y1 * n + x0] * (1 - ax) + t[y1 * n + x1] * ax;
  return top * (1 - ay) + bot * ay;
}

float Texture::macro(double u_m, double v_m) const {
  // Rotated by about 27 deg and sampled at 0.11 m per texel: period 14 m, not aligned with the
  // detail tile, so the product of the two layers does not repeat inside a 12 m tank.
  const double cu = 0.891 * u_m - 0.454 * v_m, cv = 0.454 * u_m + 0.891 * v_m;
  const double x = cu / 0.11, y = cv / 0.11;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  const int x0 = static_cast<int>(fx) & 127, y0 = static_cast<int>(fy) & 127;
  const int x1 = (x0 + 1) & 127, y1 = (y0 + 1) & 127;
  const float top = macro_[y0 * 128 + x0] * (1 - ax) + macro_[y0 * 128 + x1] * ax;
  const float bot = macro_[y1 * 128 + x0] * (1 - ax) + macro_[y1 * 128 + x1] * ax;
  return top * (1 - ay) + bot * ay;
}

Rgb Texture::sample(double u_m, double v_m, double footprint_m) const {
  const double ratio = std::max(footprint_m / texel_m_, 1.0);
  const int level = std::min(std::ilogb(ratio), static_cast<int>(levels_.size()) - 1);
  const double scale = 1.0 / (texel_m_ * static_cast<double>(1 << level));
  const Rgb c = bilinear(levels_[level], u_m * scale - 0.5, v_m * scale - 0.5);
  const float m = 1.0f + macro_strength_ * macro(u_m, v_m);
  return (c * m).cwiseMin(1.0f);
}

}  // namespace viso::sim
