#include "atoll/io/ErosionFiles.h"

#include <utility>

#include "atoll/io/Exr.h"
#include "atoll/io/Ply.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/io/Vdb.h"

namespace Atoll::io {

std::vector<std::string> writeErosionFiles(const erosion::ErosionOutcome& o, const std::string& dir, const std::string& stem) {
  StagedFiles staged(dir);
  std::vector<std::string> paths;
  if (o.height) {
    paths.push_back(staged.target(stem + ".exr"));
    writeExr(staged.stage(stem + ".exr"),
             {{"height", &*o.height, nullptr}, {"erosion", &*o.erosion, nullptr}, {"deposition", &*o.deposition, nullptr}});
  } else if (o.density) {
    paths.push_back(staged.target(stem + ".vdb"));
    std::vector<std::pair<std::string, const Grid3<float>*>> grids{{"density", &*o.density}};
    if (o.voxelErosion) grids.emplace_back("erosion", &*o.voxelErosion);
    if (o.voxelDeposition) grids.emplace_back("deposition", &*o.voxelDeposition);
    if (o.voxelMaterial) grids.emplace_back("material", &*o.voxelMaterial);
    writeDensityVdb(staged.stage(stem + ".vdb"), grids);
  }
  PlyMesh mesh;
  mesh.positions = o.mesh.positions;
  mesh.faceIndices = o.mesh.triangles;
  mesh.verticesPerFace = 3;
  if (!o.vertexErosion.empty()) {  // the mesh representation: how far each vertex moved [m]
    mesh.floatProperties.emplace_back("erosion", o.vertexErosion);
    mesh.floatProperties.emplace_back("deposition", o.vertexDeposition);
  }
  paths.push_back(staged.target(stem + ".ply"));
  writePly(staged.stage(stem + ".ply"), mesh);
  paths.push_back(staged.target(stem + ".erosion.json"));
  writeTextFile(staged.stage(stem + ".erosion.json"), o.sceneJson + "\n");
  staged.commit();
  return paths;
}

}  // namespace Atoll::io
