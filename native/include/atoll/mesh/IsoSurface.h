#pragma once
/// @file IsoSurface.h
/// @brief Triangle meshes of volumes: the iso-surface of a density grid (OpenVDB volumeToMesh).
#include "atoll/core/Grid3.h"
#include "atoll/core/TriangleMesh.h"

namespace Atoll::mesh {

/// @brief The iso-surface density = `iso` of a density grid as triangles, counter-clockwise
/// seen from outside the ground (where density < iso) [m].
/// @throws InputError if the grid is empty or iso is not in (0, 1).
TriangleMesh densityIsosurface(const Grid3<float>& density, double iso = 0.5);

}  // namespace Atoll::mesh
