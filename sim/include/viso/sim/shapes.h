#pragma once
// Analytic surface primitives of the simulated worlds: convex planar polygons (tank floor and
// walls, faces of boxes and ramps), finite cylinders (pipes, posts), ellipsoids (rocks) and a
// triangulated heightfield (lake bottom). Each one is ray-cast exactly and tessellated into
// triangles for world/mesh.ply; the heightfield's triangles are the mesh's triangles.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "viso/core/geometry.h"

namespace viso::sim {

// A ray hit: distance along the unit direction, point and outward unit normal in W, material
// and the surface texture coordinate (metres).
struct SurfaceHit {
  double t = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 n_W = Vec3::UnitZ();
  int material = 0;
  double u = 0.0, v = 0.0;
};

// A ray o + t d with unit d and its component-wise inverse (for box clipping).
struct Ray {
  Ray(const Vec3& o_W, const Vec3& d_W) : o(o_W), d(d_W), inv_d(1.0 / d_W.x(), 1.0 / d_W.y(), 1.0 / d_W.z()) {}
  Vec3 o, d, inv_d;
};

// Triangles collected from the shapes; colours are filled in by the world.
struct MeshBuilder {
  std::vector<Eigen::Vector3f> p_W;
  std::vector<std::array<double, 2>> uv;
  std::vector<int> material;
  std::vector<Eigen::Vector3i> tri;
  int add_vertex(const Vec3& p, int mat, double u, double v);
};

struct Aabb {
  Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
  void extend(const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  // Entry/exit distances of o + t d (inv_d = 1 / d); false when missed within [0, t_max].
  bool clip(const Vec3& o, const Vec3& inv_d, double t_max, double* t0, double* t1) const;
};

class Shape {
 public:
  virtual ~Shape() = default;
  // Nearest hit with t in (1e-6, t_max); d is a unit vector. Only front faces are hit.
  virtual bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const = 0;
  virtual void tessellate(double spacing_m, MeshBuilder* mesh) const = 0;
  Aabb bounds;
};

// Convex planar polygon, vertices counter-clockwise seen from the side its normal points to.
class Polygon : public Shape {
 public:
  Polygon(std::vector<Vec3> vertices, int material);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;

 private:
  std::vector<Vec3> v_;
  Vec3 n_, axis_u_, axis_v_;
  int material_;
};

// The inside of a tank: floor z = 0 and four walls of an axis-aligned square of half side
// `half`, up to `top` (open above). Materials: floor, walls at +y, -y, +x, -x.
class TankRoom : public Shape {
 public:
  TankRoom(double half, double top, int floor_mat, const std::array<int, 4>& wall_mats);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;

 private:
  double half_, top_;
  int floor_;
  std::array<int, 4> walls_;
};

// A closed group of polygons with one bounding box (box, ramp).
class Polyhedron : public Shape {
 public:
  explicit Polyhedron(std::vector<Polygon> faces);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;
  // Oriented box of half sizes `half` at T_WBox, one material for the sides and one for the top.
  static Polyhedron box(const Pose& T_WBox, const Vec3& half, int side_mat, int top_mat);
  // Ramp (wedge) of length L along the box x, width W, height H rising along x, at T_WRamp
  // (origin at the low edge's centre on the floor).
  static Polyhedron ramp(const Pose& T_WRamp, double L, double W, double H, int slope_mat, int side_mat);

 private:
  std::vector<Polygon> faces_;
};

// Several shapes behind one bounding box (e.g. the rocks of one area of the lake), so that a
// ray far from all of them costs one box test.
class ShapeGroup : public Shape {
 public:
  void add(std::unique_ptr<Shape> s);
  bool empty() const { return children_.empty(); }
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;

 private:
  std::vector<std::unique_ptr<Shape>> children_;
};

// Finite capped cylinder: centre, unit axis, radius, half length.
class Cylinder : public Shape {
 public:
  Cylinder(const Vec3& center, const Vec3& axis, double radius, double half_length, int side_mat, int cap_mat);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;

 private:
  Vec3 c_, a_, e1_, e2_;
  double r_, h_;
  int side_mat_, cap_mat_;
};

// Ellipsoid with semi-axes radii along the columns of R_WE.
class Ellipsoid : public Shape {
 public:
  Ellipsoid(const Vec3& center, const Mat3& R_WE, const Vec3& radii, int material);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;

 private:
  Vec3 c_, r_;
  Mat3 R_;
  int material_;
};

// Heightfield z = h(x, y) on a regular grid, each cell split into two triangles along the
// (i, j)-(i+1, j+1) diagonal. Upward-facing surface only.
class Heightfield : public Shape {
 public:
  Heightfield(double x0, double y0, double cell_m, int nx, int ny, std::vector<double> heights, int material);
  bool intersect(const Ray& r, double t_max, SurfaceHit* hit) const override;
  void tessellate(double spacing_m, MeshBuilder* mesh) const override;
  // Height of the triangulated surface at (x, y) (clamped to the grid).
  double height_at(double x, double y) const;

 private:
  double h(int i, int j) const { return z_[static_cast<size_t>(j) * nx_ + i]; }
  bool cell_hit(int i, int j, const Vec3& o, const Vec3& d, double t_lo, double t_hi, SurfaceHit* hit) const;
  double x0_, y0_, cell_;
  int nx_, ny_;  // vertices per side
  std::vector<double> z_;
  static constexpr int kBlock = 8;  // cells per block of the max-height acceleration grid
  int bx_, by_;
  std::vector<double> block_max_;
  int material_;
};

}  // namespace viso::sim
