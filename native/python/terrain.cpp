// Bindings of terrain-wide tools: VDB export (OpenVDB) and sky exposure (Embree).
#include <pybind11/stl.h>

#include "atoll/io/StagedFiles.h"
#include "atoll/io/Vdb.h"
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
        io::writeAtomically(path, [&](const std::string& temporary) { io::writeHeightFieldVdb(temporary, h, voxelSize, bottom); });
      },
      py::arg("height"), py::arg("origin"), py::arg("cell_size"), py::arg("path"), py::arg("voxel_size"),
      py::arg("bottom"), "Writes the ground under a height field as a VDB 'density' grid");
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
}

}  // namespace Atoll::python
