// Bindings of particle erosion: scene in, numpy grids and a mass balance out.
#include <pybind11/stl.h>
#include <tbb/task_arena.h>

#include <map>
#include <optional>

#include "atoll/io/Exr.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Presets.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/io/Vdb.h"
#include "atoll/pipeline/SceneRun.h"
#include "convert.h"

namespace Atoll::python {

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// A triangle mesh from (n, 3) vertices and (m, 3) vertex indices.
TriangleMesh meshFromNumpy(const FloatArray& vertices, const IndexArray& faces) {
  if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("mesh_vertices", "must be an (n, 3) array");
  if (faces.ndim() != 2 || faces.shape(1) != 3) throw InputError("mesh_faces", "must be an (m, 3) array of triangles");
  TriangleMesh m;
  m.positions.assign(vertices.data(), vertices.data() + vertices.size());
  m.triangles.reserve(static_cast<std::size_t>(faces.size()));
  const std::int64_t nv = vertices.shape(0);
  for (py::ssize_t k = 0; k < faces.size(); ++k) {
    const std::int64_t v = faces.data()[k];
    if (v < 0 || v >= nv)
      throw InputError("mesh_faces", "index " + std::to_string(v) + " is not a vertex (0.." + std::to_string(nv - 1) + ")");
    m.triangles.push_back(static_cast<std::uint32_t>(v));
  }
  return m;
}

erosion::ErosionOutcome erode(const std::string& sceneJson, const std::optional<FloatArray>& height,
                              std::pair<double, double> origin, std::pair<double, double> cell, JobControl* job, int threads,
                              const std::optional<FloatArray>& meshVertices, const std::optional<IndexArray>& meshFaces) {
  std::optional<Grid<float>> given;
  if (height) given = fromNumpy<float>(*height, "height", origin, cell);
  if (meshVertices.has_value() != meshFaces.has_value())
    throw InputError("mesh", "give both mesh_vertices and mesh_faces, or neither");
  std::optional<TriangleMesh> givenMesh;
  if (meshVertices) givenMesh = meshFromNumpy(*meshVertices, *meshFaces);
  if (threads < 0 || threads > 1024) throw InputError("threads", "must be 0 (all cores) or a thread count");
  erosion::ErosionOutcome o;
  {
    py::gil_scoped_release release;
    // An arena of its own: the thread count applies to this call only, not to concurrent ones.
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute(
        [&] { o = pipeline::runErosionScene(sceneJson, given ? &*given : nullptr, job, givenMesh ? &*givenMesh : nullptr); });
  }
  return o;
}

Grid3<float> grid3FromNumpy(const py::array_t<float, py::array::c_style | py::array::forcecast>& a, const std::string& name,
                            std::tuple<double, double, double> origin, double voxel) {
  if (a.ndim() != 3) throw InputError(name, "must be a 3D array (nz, ny, nx)");
  Grid3Geometry g{static_cast<int>(a.shape(2)), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)),
                  Vec3(std::get<0>(origin), std::get<1>(origin), std::get<2>(origin)), voxel};
  if (!(voxel > 0)) throw InputError("voxel_size", "must be positive");
  Grid3<float> grid(g);
  std::copy(a.data(), a.data() + grid.size(), grid.data());
  return grid;
}

}  // namespace

void bindErosion(py::module_& m) {
  m.def("erosion_preset_names", &io::erosionPresetNames, "Names of the built-in erosion presets");
  m.def("erosion_preset_json", &io::erosionPresetJson, py::arg("name"), "A built-in erosion preset as JSON text");
  m.def("resolve_erosion_scene", &pipeline::resolveErosionScene, py::arg("scene_json"),
        "The preset with the scene's overrides applied, validated, as JSON text");
  m.def("erode", &erode, py::arg("scene_json"), py::arg("height") = py::none(), py::arg("origin") = std::make_pair(0.0, 0.0),
        py::arg("cell_size") = std::make_pair(1.0, 1.0), py::arg("job") = nullptr, py::arg("threads") = 0,
        py::arg("mesh_vertices") = py::none(), py::arg("mesh_faces") = py::none(),
        "Runs a scene's erosion section; returns an ErosionResult (numpy views of its grids and mesh, the mass balance)");
  m.def(
      "write_density_vdb",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& density,
         const std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>>& erosionGrid,
         const std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>>& depositionGrid,
         std::tuple<double, double, double> origin, double voxel, const std::string& path,
         const std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>>& materialGrid) {
        std::vector<std::pair<std::string, Grid3<float>>> grids;
        grids.emplace_back("density", grid3FromNumpy(density, "density", origin, voxel));
        if (erosionGrid) grids.emplace_back("erosion", grid3FromNumpy(*erosionGrid, "erosion", origin, voxel));
        if (depositionGrid) grids.emplace_back("deposition", grid3FromNumpy(*depositionGrid, "deposition", origin, voxel));
        if (materialGrid) grids.emplace_back("material", grid3FromNumpy(*materialGrid, "material", origin, voxel));
        std::vector<std::pair<std::string, const Grid3<float>*>> named;
        for (const auto& [name, grid] : grids) named.emplace_back(name, &grid);
        py::gil_scoped_release release;
        io::writeAtomically(path, [&](const std::string& temporary) { io::writeDensityVdb(temporary, named); });
      },
      py::arg("density"), py::arg("erosion"), py::arg("deposition"), py::arg("origin"), py::arg("voxel_size"), py::arg("path"),
      py::arg("material") = py::none(), "Writes density (and erosion/deposition/material) voxels as sparse VDB float grids");
  m.def(
      "write_height_exr",
      [](const std::string& path,
         const std::vector<std::pair<std::string, py::array_t<float, py::array::c_style | py::array::forcecast>>>& channels,
         std::pair<double, double> origin, std::pair<double, double> cell) {
        std::vector<Grid<float>> grids;
        for (const auto& [name, array] : channels) grids.push_back(fromNumpy<float>(array, name, origin, cell));
        std::vector<io::ExrChannel> named;
        for (std::size_t k = 0; k < grids.size(); ++k) named.push_back({channels[k].first, &grids[k], nullptr});
        py::gil_scoped_release release;
        io::writeAtomically(path, [&](const std::string& temporary) { io::writeExr(temporary, named); });
      },
      py::arg("path"), py::arg("channels"), py::arg("origin"), py::arg("cell_size"),
      "Writes named (ny, nx) float grids as the FLOAT channels of an EXR (north up)");
  m.def(
      "write_mesh_ply",
      [](const std::string& path, const py::array_t<float, py::array::c_style | py::array::forcecast>& vertices,
         const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& faces,
         const std::map<std::string, FloatArray>& attributes) {
        if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("vertices", "must be (n, 3)");
        if (faces.ndim() != 2 || faces.shape(1) != 3) throw InputError("faces", "must be (m, 3)");
        io::PlyMesh mesh;
        mesh.positions.assign(vertices.data(), vertices.data() + vertices.size());
        mesh.faceIndices.assign(faces.data(), faces.data() + faces.size());
        mesh.verticesPerFace = 3;
        for (const auto& [name, values] : attributes)
          mesh.floatProperties.emplace_back(name, std::vector<float>(values.data(), values.data() + values.size()));
        py::gil_scoped_release release;
        io::writeAtomically(path, [&](const std::string& temporary) { io::writePly(temporary, mesh); });
      },
      py::arg("path"), py::arg("vertices"), py::arg("faces"), py::arg("attributes") = std::map<std::string, FloatArray>{},
      "Writes a triangle mesh as binary PLY, with optional per-vertex float attributes {name: (n,) array}");
}

}  // namespace Atoll::python
