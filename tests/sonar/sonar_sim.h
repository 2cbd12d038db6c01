#pragma once
// Test-only ray-cast simulator of a Sonar 3D-15-like imaging sonar in a scene of analytic planes,
// vertical cylinders and spheres, with ground truth (hit primitive, surface normal).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "viso/core/geometry.h"
#include "viso/core/messages.h"
#include "viso/sonar/sonar_file.h"

namespace viso::sonar::testing {

struct Plane {  // points x with n . x = d (n unit, world frame)
  Eigen::Vector3d n;
  double d;
};
struct Cylinder {  // axis parallel to z through c (x, y), radius r
  Eigen::Vector2d c;
  double r;
};
struct Sphere {
  Eigen::Vector3d c;
  double r;
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<Cylinder> cylinders;
  std::vector<Sphere> spheres;

  // Nearest hit t > 0 of o + t u; returns false on a miss. n_W: surface normal at the hit.
  bool raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& u, double* t_hit,
               Eigen::Vector3d* n_W, int* id) const {
    double best = std::numeric_limits<double>::infinity();
    int k = 0;
    for (const Plane& p : planes) {
      const double den = p.n.dot(u);
      if (std::abs(den) > 1e-9) {
        const double t = (p.d - p.n.dot(o)) / den;
        if (t > 1e-6 && t < best) best = t, *n_W = p.n, *id = k;
      }
      ++k;
    }
    for (const Cylinder& c : cylinders) {
      const Eigen::Vector2d oo = o.head<2>() - c.c, uu = u.head<2>();
      const double a = uu.squaredNorm(), b = 2 * oo.dot(uu), cc = oo.squaredNorm() - c.r * c.r;
      const double disc = b * b - 4 * a * cc;
      if (a > 1e-12 && disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        if (t > 1e-6 && t < best) {
          best = t;
          const Eigen::Vector2d q = oo + t * uu;
          *n_W = Eigen::Vector3d(q.x(), q.y(), 0).normalized();
          *id = k;
        }
      }
      ++k;
    }
    for (const Sphere& s : spheres) {
      const Eigen::Vector3d oo = o - s.c;
      const double b = 2 * oo.dot(u), cc = oo.squaredNorm() - s.r * s.r;
      const double disc = b * b - 4 * cc;
      if (disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / 2;
        if (t > 1e-6 && t < best) best = t, *n_W = (oo + t * u).normalized(), *id = k;
      }
      ++k;
    }
    *t_hit = best;
    return std::isfinite(best);
  }
};

struct SimHit {
  Eigen::Vector3d p_W;  // true surface point
  Eigen::Vector3d n_W;
  int id;
};

// The returns' physics. The default is a pencil beam with Gaussian range noise; simulator_sonar()
// is the sensor of `viso sim` (sim/src/sonar_sim.cpp, SonarParams' defaults): each echo comes
// from a direction spread inside the beam footprint but is reported on the beam axis, the range
// noise grows with range, returns thin out towards grazing incidence and some are missing, and a
// few beams return a water-column echo before the surface.
struct SonarModel {
  double range_sigma_m = 0.01;      // range noise at 0 m [m]
  double range_sigma_per_m = 0.0;   // its growth per metre of range
  double beam_spread_rad = 0.0;     // sigma of the echo direction within the footprint
  double grazing_cutoff_deg = 90.0; // no return beyond this incidence angle
  double grazing_soft_deg = 0.0;    // linear fade over this band below the cutoff
  double dropout = 0.0;             // probability of a missing return
  double spurious = 0.0;            // probability of a water-column echo per beam
};
inline SonarModel simulator_sonar() {
  SonarModel m;
  m.range_sigma_m = 0.015;
  m.range_sigma_per_m = 0.002;
  m.beam_spread_rad = 0.8 * M_PI / 180.0;
  m.grazing_cutoff_deg = 78.0;
  m.grazing_soft_deg = 20.0;
  m.dropout = 0.25;
  m.spurious = 0.004;
  return m;
}

// One scan from a sonar at T_WSo: width x height beams over the fan. hits (true surface point and
// normal, primitive) are those of the surface returns, in the order of the scan's points, and
// only when the model has no spurious echoes (a spurious return has no surface).
inline SonarScan simulate_scan(const Scene& scene, const Pose& T_WSo, std::mt19937* rng, const SonarModel& m,
                               double range_max_m = 15.0, std::vector<SimHit>* hits = nullptr, int width = 256,
                               int height = 64, double fov_h = 90.0, double fov_v = 40.0) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double cos_cut = std::cos(m.grazing_cutoff_deg * M_PI / 180.0);
  const double cos_soft = std::cos(std::max(0.0, m.grazing_cutoff_deg - m.grazing_soft_deg) * M_PI / 180.0);
  const bool pencil = m.beam_spread_rad == 0.0 && m.grazing_cutoff_deg >= 90.0 && m.dropout == 0.0 && m.spurious == 0.0;
  SonarScan s;
  for (int py = 0; py < height; ++py)
    for (int px = 0; px < width; ++px) {
      const Eigen::Vector3d b_So =
          range_pixel_to_point(px, py, 1.0f, width, height, fov_h, fov_v).cast<double>().normalized();
      Eigen::Vector3d d_So = b_So;
      if (m.beam_spread_rad > 0.0) {
        Eigen::Vector3d e1 = b_So.cross(Eigen::Vector3d::UnitZ());
        if (e1.norm() < 1e-6) e1 = Eigen::Vector3d::UnitY();
        e1.normalize();
        const Eigen::Vector3d e2 = b_So.cross(e1);
        const double a = N(*rng), c = N(*rng);
        d_So = (b_So + m.beam_spread_rad * a * e1 + m.beam_spread_rad * c * e2).normalized();
      }
      const Eigen::Vector3d d_W = T_WSo.R * d_So;
      double t;
      Eigen::Vector3d n_W;
      int id;
      const bool found = scene.raycast(T_WSo.p, d_W, &t, &n_W, &id) && t <= range_max_m;
      auto surface_return = [&](double r) {  // reported on the beam axis b at range r
        s.points_So_m.push_back((r * b_So).cast<float>());
        s.intensity.push_back(100.0f);
        if (hits) hits->push_back({T_WSo.p + t * d_W, n_W, id});
      };
      if (pencil) {  // the pencil beam draws one number per return, as it always has
        if (found) surface_return(t + (m.range_sigma_m > 0 ? m.range_sigma_m * N(*rng) : 0.0));
        continue;
      }
      const double u_drop = U(*rng), u_graze = U(*rng), u_spur = U(*rng), u_r = U(*rng), n_r = N(*rng);
      if (found) {
        const double cos_inc = std::abs(n_W.dot(d_W));
        const double keep = std::clamp((cos_inc - cos_cut) / std::max(cos_soft - cos_cut, 1e-6), 0.0, 1.0);
        if (u_graze < keep && u_drop >= m.dropout) {
          surface_return(t + (m.range_sigma_m + m.range_sigma_per_m * t) * n_r);
          continue;
        }
      }
      if (u_spur < m.spurious) {
        const double r = 0.3 + u_r * ((found ? t : range_max_m) - 0.3);
        s.points_So_m.push_back((r * b_So).cast<float>());
        s.intensity.push_back(20.0f);
      }
    }
  return s;
}

// A pencil beam with Gaussian range noise (range_sigma_m; 0: noise-free).
inline SonarScan simulate_scan(const Scene& scene, const Pose& T_WSo, std::mt19937* rng,
                               double range_sigma_m = 0.01, double range_max_m = 15.0,
                               std::vector<SimHit>* hits = nullptr, int width = 256,
                               int height = 64, double fov_h = 90.0, double fov_v = 40.0) {
  SonarModel m;
  m.range_sigma_m = range_sigma_m;
  return simulate_scan(scene, T_WSo, rng, m, range_max_m, hits, width, height, fov_h, fov_v);
}

// A tank-like structured scene: floor, two walls, pillars, a few boulders.
inline Scene tank_scene() {
  Scene sc;
  sc.planes.push_back({Eigen::Vector3d(0, 0, 1), -3.0});                   // floor z = -3
  sc.planes.push_back({Eigen::Vector3d(-1, 0, 0), -10.0});                 // wall x = 10
  sc.planes.push_back({Eigen::Vector3d(0, -1, 0), -6.0});                  // wall y = 6
  sc.planes.push_back({Eigen::Vector3d(0, 1, 0), -6.0});                   // wall y = -6
  sc.cylinders.push_back({Eigen::Vector2d(6, 2), 0.6});
  sc.cylinders.push_back({Eigen::Vector2d(5, -2.5), 0.4});
  sc.cylinders.push_back({Eigen::Vector2d(8, 0), 0.5});
  sc.spheres.push_back({Eigen::Vector3d(4, 1, -2.6), 0.8});
  sc.spheres.push_back({Eigen::Vector3d(7, -1, -2.4), 1.0});
  return sc;
}

// Sonar looking forward and 20 deg down (x forward, y right, z down: R_WSo maps those to
// world x forward, -y, -z).
inline Pose sonar_pose(const Eigen::Vector3d& p_W, double yaw_rad, double tilt_down_rad = 0.35) {
  const Mat3 R_flip = (Mat3() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  const Mat3 R_tilt = Eigen::AngleAxisd(-tilt_down_rad, Vec3::UnitY()).toRotationMatrix();
  const Mat3 R_yaw = Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  return Pose(R_yaw * R_flip * R_tilt, p_W);
}

}  // namespace viso::sonar::testing

namespace viso::sonar::testing {

// Id of the primitive whose surface is nearest to p_W and that distance.
inline int nearest_primitive(const Scene& sc, const Eigen::Vector3d& p_W, double* dist = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  int id = -1, k = 0;
  for (const Plane& p : sc.planes) {
    const double d = std::abs(p.n.dot(p_W) - p.d);
    if (d < best) best = d, id = k;
    ++k;
  }
  for (const Cylinder& c : sc.cylinders) {
    const double d = std::abs((p_W.head<2>() - c.c).norm() - c.r);
    if (d < best) best = d, id = k;
    ++k;
  }
  for (const Sphere& s : sc.spheres) {
    const double d = std::abs((p_W - s.c).norm() - s.r);
    if (d < best) best = d, id = k;
    ++k;
  }
  if (dist) *dist = best;
  return id;
}

}  // namespace viso::sonar::testing

namespace viso::sonar::testing {

// The sonar extrinsic of the simulations: 30 cm ahead, 20 cm below the IMU, looking 20 deg down.
inline Pose sim_T_ISo() { return sonar_pose(Vec3(0.3, 0.0, -0.2), 0.0, 0.35); }

// Ground truth of the body (IMU, z up): forward 0.25 m/s with sway and heave, yaw rate 0.1 rad/s.
struct Truth {
  Pose T_WI(double t) const {
    return Pose(Eigen::AngleAxisd(0.1 * t - 0.3, Vec3::UnitZ()).toRotationMatrix(),
                Vec3(0.25 * t, 0.4 * std::sin(0.5 * t), 0.05 * std::sin(t)));
  }
  Vec3 v_W(double t) const { return Vec3(0.25, 0.2 * std::cos(0.5 * t), 0.05 * std::cos(t)); }
  Vec3 a_W(double t) const { return Vec3(0.0, -0.1 * std::sin(0.5 * t), -0.05 * std::sin(t)); }
  Vec3 w_I() const { return Vec3(0, 0, 0.1); }
};

}  // namespace viso::sonar::testing
