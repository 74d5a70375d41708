// Bindings of terrain-wide tools: VDB export (OpenVDB), sky exposure and mesh heights (Embree).
#include <pybind11/stl.h>

#include <cstdint>
#include <vector>

#include "atoll/io/StagedFiles.h"
#include "atoll/io/Vdb.h"
#include "atoll/terrain/MeshHeights.h"
#include "atoll/terrain/SkyExposure.h"
#include "convert.h"

namespace Atoll::python {

void bindTerrain(py::module_& m) {
  m.def(
      "write_height_vdb",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& height, std::pair<double, double> origin,
         std::pair<double, double> cell, const std::string& path, double voxelSize, double bottom) {
        const Grid<float> h = fromNumpy<float>(height, "height", origin, cell);
        py::gil_scoped_release release;
        io::writeAtomically(path,
                            [&](const std::string& temporary) { io::writeHeightFieldVdb(temporary, h, voxelSize, bottom); });
      },
      py::arg("height"), py::arg("origin"), py::arg("cell_size"), py::arg("path"), py::arg("voxel_size"), py::arg("bottom"),
      "Writes the ground under a height field as a VDB 'density' grid");
  m.def(
      "vdb_summary",
      [](const std::string& path) {
        const io::VdbSummary s = io::readVdbSummary(path);
        py::list grids;
        for (const auto& g : s.grids) {
          py::dict d;
          d["name"] = g.name;
          d["active_voxels"] = g.activeVoxelCount;
          d["voxel_size"] = g.voxelSize;
          d["bbox_min"] = py::make_tuple(g.worldMin[0], g.worldMin[1], g.worldMin[2]);
          d["bbox_max"] = py::make_tuple(g.worldMax[0], g.worldMax[1], g.worldMax[2]);
          grids.append(d);
        }
        return grids;
      },
      py::arg("path"), "Names, active voxel counts and world bounds of the grids of a VDB file");
  m.def(
      "sky_exposure",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& height, std::pair<double, double> origin,
         std::pair<double, double> cell, int rays, std::uint64_t seed) {
        const Grid<float> h = fromNumpy<float>(height, "height", origin, cell);
        Grid<float> e;
        {
          py::gil_scoped_release release;
          e = terrain::skyExposure(h, rays, seed);
        }
        return toNumpy(std::move(e));
      },
      py::arg("height"), py::arg("origin"), py::arg("cell_size"), py::arg("rays") = 32, py::arg("seed") = 0,
      "Cosine-weighted fraction of the sky visible from each sample (Embree ray queries)");
  m.def(
      "sample_mesh_heights",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& vertices,
         const py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast>& triangles, std::pair<double, double> origin,
         std::pair<double, double> cell, std::pair<int, int> shape, float missing) {
        if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("vertices", "must be an (n, 3) array");
        if (triangles.ndim() != 2 || triangles.shape(1) != 3) throw InputError("triangles", "must be an (m, 3) array");
        const std::vector<float> positions(vertices.data(), vertices.data() + vertices.size());
        const std::vector<std::uint32_t> indices(triangles.data(), triangles.data() + triangles.size());
        GridGeometry g;
        g.ny = shape.first;
        g.nx = shape.second;
        g.origin = {origin.first, origin.second};
        g.cellSize = {cell.first, cell.second};
        Grid<float> h;
        {
          py::gil_scoped_release release;
          h = terrain::sampleMeshHeights(positions, indices, g, missing);
        }
        return toNumpy(std::move(h));
      },
      py::arg("vertices"), py::arg("triangles"), py::arg("origin"), py::arg("cell_size"), py::arg("shape"), py::arg("missing"),
      "Height of the highest surface of a triangle mesh over each grid sample (Embree ray queries)");
}

}  // namespace Atoll::python
