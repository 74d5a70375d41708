#include "atoll/flow/GridFlow.h"

#include "FlowGrid.h"
#include "atoll/core/Error.h"

namespace Atoll::flow {

using detail::checkGeometry3;
using detail::finite;
using detail::trilinear;

GridFlow::GridFlow(Grid3<Vec3> velocities, OutsideGrid outside) : grid_(std::move(velocities)), outside_(outside) {
  checkGeometry3(grid_.geometry(), "grid", 1);
  if (grid_.size() != grid_.geometry().count()) throw InputError("grid", "value count does not match nx * ny * nz");
  for (const Vec3& v : grid_.values())
    if (!finite(v)) throw InputError("grid", "contains a non-finite velocity");
}

Vec3 GridFlow::velocity(const Vec3& p) const {
  const Grid3Geometry& g = grid_.geometry();
  const Vec3 q = (p - g.origin) / g.voxelSize;
  if (outside_ == OutsideGrid::Zero) {
    const auto out = [](double c, int n) { return n > 1 && !(c >= 0.0 && c <= n - 1.0); };
    if (out(q.x, g.nx) || out(q.y, g.ny) || out(q.z, g.nz)) return Vec3(0.0);
  }
  return trilinear(grid_, q.x, q.y, q.z);
}

}  // namespace Atoll::flow
