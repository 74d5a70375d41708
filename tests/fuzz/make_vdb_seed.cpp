/// @file make_vdb_seed.cpp
/// @brief Writes the seed inputs of fuzz_vdb (tests/fuzz/corpus/vdb) and tests/fuzz/regressions/vdb:
/// small VDB files holding a "vel" vector grid and a "density" float grid, the way flows and
/// density volumes arrive. Built only with ATOLL_FUZZ; run by hand:
///   build-san/bin/make_vdb_seed tests/fuzz/corpus/vdb
// Default visibility around OpenVDB, as in native/src/io/Vdb.cpp.
#pragma GCC visibility push(default)
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#pragma GCC visibility pop

#include <cstdio>
#include <string>

namespace {

openvdb::math::Transform::Ptr transform(double voxelSize, double x, double y, double z) {
  openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(voxelSize);
  xf->postTranslate(openvdb::Vec3d(x, y, z));
  return xf;
}

template <class GridT>
typename GridT::Ptr box(const std::string& name, const typename GridT::ValueType& value, int n, double voxelSize) {
  typename GridT::Ptr g = GridT::create(openvdb::zeroVal<typename GridT::ValueType>());
  g->setName(name);
  g->setGridClass(openvdb::GRID_UNKNOWN);
  g->setTransform(transform(voxelSize, -1.0, -1.0, 0.5));
  typename GridT::Accessor acc = g->getAccessor();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        typename GridT::ValueType v = value;
        v *= static_cast<float>(1 + i + 2 * j + 3 * k) / float(6 * n);
        acc.setValue(openvdb::Coord(i, j, k), v);
      }
  return g;
}

void write(const std::string& path, const openvdb::GridPtrVec& grids, uint32_t compression) {
  openvdb::io::File file(path);
  file.setCompression(compression);
  file.write(grids);
  file.close();
  std::printf("wrote %s\n", path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  openvdb::initialize();
  const uint32_t zip = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
  // Both grids in one file, ZIP (as Atoll writes). (Without any compression a file holds the
  // full 32^3 tile table of its top internal node: over 64 KB, too big for a seed.)
  openvdb::GridPtrVec both{box<openvdb::Vec3SGrid>("vel", openvdb::Vec3s(1.0f, -0.5f, 0.25f), 5, 0.5),
                           box<openvdb::FloatGrid>("density", 1.0f, 6, 0.5)};
  write(dir + "/vel_density_zip.vdb", both, zip);
  // Double-precision grids (vec3d, double), active-mask compression only.
  openvdb::GridPtrVec dbl{box<openvdb::Vec3DGrid>("vel", openvdb::Vec3d(0.0, 2.0, -1.0), 3, 1.0),
                          box<openvdb::DoubleGrid>("density", 0.5, 3, 1.0)};
  write(dir + "/vel_density_double.vdb", dbl, openvdb::io::COMPRESS_ACTIVE_MASK);
  // Half-float storage.
  openvdb::GridPtrVec half{box<openvdb::Vec3SGrid>("vel", openvdb::Vec3s(0.5f, 0.5f, 0.5f), 9, 0.25),
                           box<openvdb::FloatGrid>("density", 0.75f, 9, 0.25)};
  for (auto& g : half) g->setSaveFloatAsHalf(true);
  write(dir + "/vel_density_half.vdb", half, zip);
  // A few bytes claiming billions of voxels: one root tile each (4096^3 voxels).
  openvdb::Vec3SGrid::Ptr vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
  vel->setName("vel");
  vel->tree().addTile(3, openvdb::Coord(0), openvdb::Vec3s(1.0f, 0.0f, 0.0f), true);
  openvdb::FloatGrid::Ptr density = openvdb::FloatGrid::create(0.0f);
  density->setName("density");
  density->tree().addTile(3, openvdb::Coord(0), 1.0f, true);
  write(dir + "/huge_claim.vdb", openvdb::GridPtrVec{vel, density}, zip);
  return 0;
}
