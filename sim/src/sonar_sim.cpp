#include "viso/sim/sonar_sim.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace viso::sim {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

Vec3 sonar_beam_direction(int px, int py, int width, int height, double fov_h_deg, double fov_v_deg) {
  const double yaw = (static_cast<double>(px) / (width - 1) * fov_h_deg - fov_h_deg / 2) * kDeg;
  const double pitch = (static_cast<double>(py) / (height - 1) * fov_v_deg - fov_v_deg / 2) * kDeg;
  return Vec3(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), -std::sin(pitch));
}

SonarSimulator::SonarSimulator(const World& world, const SonarParams& p) : world_(world), p_(p) {
  if (p.width < 2 || p.height < 2) throw std::invalid_argument("sonar.width and sonar.height must be >= 2");
  if (!(p.range_min_m > 0 && p.range_max_m > p.range_min_m))
    throw std::invalid_argument("sonar: need 0 < range_min_m < range_max_m");
  beams_So_.reserve(static_cast<size_t>(p.width) * p.height);
  for (int py = 0; py < p.height; ++py)
    for (int px = 0; px < p.width; ++px)
      beams_So_.push_back(sonar_beam_direction(px, py, p.width, p.height, p.fov_horizontal_deg, p.fov_vertical_deg));
}

SonarScan SonarSimulator::scan(const Pose& T_WSo, TimeNs t_ns, std::uint64_t seed) const {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  const double spread = p_.beam_spread_deg * kDeg;
  const double cos_cut = std::cos(p_.grazing_cutoff_deg * kDeg);
  const double cos_soft = std::cos(std::max(0.0, p_.grazing_cutoff_deg - p_.grazing_soft_deg) * kDeg);
  SonarScan s;
  s.t_ns = t_ns;
  s.source = "simulated";
  for (const Vec3& b : beams_So_) {
    // Echo direction: the beam axis perturbed inside the footprint (small-angle Gaussian).
    Vec3 e1 = b.cross(Vec3::UnitZ());
    if (e1.norm() < 1e-6) e1 = Vec3::UnitY();
    e1.normalize();
    const Vec3 e2 = b.cross(e1);
    const Vec3 d_So = (b + spread * N(rng) * e1 + spread * N(rng) * e2).normalized();
    const Vec3 d_W = T_WSo.R * d_So;
    SurfaceHit hit;
    const bool found = world_.ray_cast(T_WSo.p, d_W, p_.range_max_m, &hit) && hit.t >= p_.range_min_m;
    const double u_drop = U(rng), u_graze = U(rng), u_spur = U(rng), u_r = U(rng);
    const double n_r = N(rng), n_i = N(rng);
    if (found) {
      const double cos_inc = std::abs(hit.n_W.dot(d_W));
      // Fewer echoes towards grazing: none beyond the cutoff, linear fade over the soft band.
      const double keep = std::clamp((cos_inc - cos_cut) / std::max(cos_soft - cos_cut, 1e-6), 0.0, 1.0);
      if (u_graze < keep && u_drop >= p_.dropout) {
        const double sigma = p_.range_noise_m + p_.range_noise_per_m * hit.t;
        const double r = std::clamp(hit.t + sigma * n_r, p_.range_min_m, p_.range_max_m);
        const double inten = 700.0 * std::pow(cos_inc, 1.5) * std::exp(-0.08 * hit.t) * (2.0 / (2.0 + hit.t)) *
                             std::max(0.0, 1.0 + p_.intensity_noise * n_i);
        s.points_So_m.push_back((r * b).cast<float>());
        s.intensity.push_back(static_cast<float>(std::clamp(inten, 1.0, 255.0)));
        continue;
      }
    }
    if (u_spur < p_.spurious) {
      // Echo from something in the water column (fish, particles, multipath), before the surface.
      const double r_end = found ? hit.t : p_.range_max_m;
      const double r = p_.range_min_m + u_r * (r_end - p_.range_min_m);
      s.points_So_m.push_back((r * b).cast<float>());
      s.intensity.push_back(static_cast<float>(5.0 + 30.0 * U(rng)));
    }
  }
  return s;
}

}  // namespace viso::sim
