/// @file IsoSurface.cpp
/// @brief Iso-surfaces of density grids with OpenVDB's volumeToMesh (the mesh layer's only
/// OpenVDB translation unit; io/Vdb.cpp is the other).
#include "atoll/mesh/IsoSurface.h"

#include <cmath>
#include <vector>

#include "atoll/core/Error.h"

// As in io/Vdb.cpp: OpenVDB's per-type statics must keep default visibility (the Python
// module's version script still localises everything but PyInit__atoll).
#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#include <openvdb/tools/VolumeToMesh.h>
#pragma GCC visibility pop

namespace Atoll::mesh {

TriangleMesh densityIsosurface(const Grid3<float>& density, double iso) {
  const Grid3Geometry& g = density.geometry();
  if (g.count() == 0) throw InputError("density", "is empty");
  if (!std::isfinite(iso) || iso <= 0.0 || iso >= 1.0) throw InputError("iso", "must be in (0, 1)");
  openvdb::initialize();  // idempotent
  // iso - density: negative inside the ground, as a level set, so volumeToMesh faces outwards.
  auto grid = openvdb::FloatGrid::create(static_cast<float>(iso));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(g.voxelSize));
  grid->transform().postTranslate(openvdb::Vec3d(g.origin.x, g.origin.y, g.origin.z));
  auto accessor = grid->getAccessor();
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const float d = density(i, j, k);
        if (d > 1e-6f) accessor.setValue(openvdb::Coord(i, j, k), static_cast<float>(iso) - d);
      }
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0);
  TriangleMesh out;
  out.positions.reserve(points.size() * 3);
  for (const auto& p : points) out.positions.insert(out.positions.end(), {p.x(), p.y(), p.z()});
  out.triangles.reserve(triangles.size() * 3 + quads.size() * 6);
  // OpenVDB winds faces clockwise seen from outside; Atoll meshes are counter-clockwise.
  for (const auto& t : triangles) out.triangles.insert(out.triangles.end(), {t[2], t[1], t[0]});
  for (const auto& q : quads) out.triangles.insert(out.triangles.end(), {q[3], q[2], q[1], q[3], q[1], q[0]});
  return out;
}

}  // namespace Atoll::mesh
