#include "viso/sim/shapes.h"

namespace viso::sim {

void ShapeGroup::add(std::unique_ptr<Shape> s) {
  bounds.extend(s->bounds.lo);
  bounds.extend(s->bounds.hi);
  children_.push_back(std::move(s));
}

bool ShapeGroup::intersect(const Ray& ray, double t_max, SurfaceHit* hit) const {
  double t0, t1;
  if (!bounds.clip(ray.o, ray.inv_d, t_max, &t0, &t1)) return false;
  bool any = false;
  for (const auto& c : children_)
    if (c->intersect(ray, t_max, hit)) t_max = hit->t, any = true;
  return any;
}

void ShapeGroup::tessellate(double spacing_m, MeshBuilder* mesh) const {
  for (const auto& c : children_) c->tessellate(spacing_m, mesh);
}

}  // namespace viso::sim
