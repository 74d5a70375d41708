// The result of an erosion run, bound once: the engine's ErosionOutcome itself, its grids and
// mesh seen from numpy without copies (views that keep the result alive), written by
// the same io::writeErosionFiles as the CLI's, picklable, and constructible from its fields (the
// worker process rebuilds it from the arrays it sends back).
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iterator>

#include "atoll/erosion/ErosionRun.h"
#include "atoll/io/ErosionFiles.h"
#include "convert.h"

namespace Atoll::python {
namespace {

using erosion::ErosionOutcome;

template <class T>
std::optional<py::array_t<T>> gridView(const std::optional<Grid<T>>& g, const py::object& owner) {
  if (!g) return std::nullopt;
  return view(g->data(), {g->ny(), g->nx()}, owner);
}

template <class T>
std::optional<py::array_t<T>> grid3View(const std::optional<Grid3<T>>& g, const py::object& owner) {
  if (!g) return std::nullopt;
  const Grid3Geometry& v = g->geometry();
  return view(g->data(), {v.nz, v.ny, v.nx}, owner);
}

py::dict reportDict(const ErosionOutcome& o) {
  const erosion::ErosionReport& r = o.report;
  py::dict d;
  d["detached"] = r.detached;
  d["deposited"] = r.deposited;
  d["emitted"] = r.emitted;
  d["suspended"] = r.suspended;
  d["lost"] = r.lost;
  d["not_applied"] = r.notApplied;
  d["volume_before"] = r.volumeBefore;
  d["volume_after"] = r.volumeAfter;
  d["particles"] = r.particles;
  d["steps"] = r.steps;
  d["contacts"] = r.contacts;
  d["skipped_emissions"] = r.skippedEmissions;
  d["conserves_matter"] = o.conservesMatter;
  const double scale = std::max({1e-12, r.detached, r.deposited, 1e-9 * r.volumeBefore});
  d["balanced"] =
      std::abs(r.particleBalance()) <= 1e-6 * scale && std::abs(r.terrainBalance()) <= 1e-6 * scale + 1e-9 * r.volumeBefore;
  d["flow_refreshes"] = o.flowRefreshes;
  return d;
}

// Pickling: every field as plain Python values and bytes (convert.h), and back.
template <class T>
py::object grid3State(const std::optional<Grid3<T>>& g) {
  if (!g) return py::none();
  const Grid3Geometry& v = g->geometry();
  return py::make_tuple(v.nx, v.ny, v.nz, v.origin.x, v.origin.y, v.origin.z, v.voxelSize,
                        py::bytes(reinterpret_cast<const char*>(g->data()), g->size() * sizeof(T)));
}

template <class T>
std::optional<Grid3<T>> grid3FromState(const py::object& s) {
  if (s.is_none()) return std::nullopt;
  const auto t = s.cast<py::tuple>();
  Grid3Geometry v{t[0].cast<int>(), t[1].cast<int>(), t[2].cast<int>(),
                  Vec3(t[3].cast<double>(), t[4].cast<double>(), t[5].cast<double>()), t[6].cast<double>()};
  Grid3<T> g(v);
  const std::string bytes = t[7].cast<std::string>();
  if (bytes.size() != g.size() * sizeof(T)) throw InputError("state", "a voxel grid's values do not match its size");
  std::memcpy(g.data(), bytes.data(), bytes.size());
  return g;
}

py::tuple outcomeState(const ErosionOutcome& o) {
  const erosion::ErosionReport& r = o.report;
  py::list paths;
  for (const auto& p : r.trajectories) {
    py::list q;
    for (const Vec3& x : p) q.append(py::make_tuple(x.x, x.y, x.z));
    paths.append(q);
  }
  py::tuple report = py::make_tuple(r.detached, r.deposited, r.suspended, r.lost, r.notApplied, r.volumeBefore, r.volumeAfter,
                                    r.particles, r.steps, r.contacts, r.skippedEmissions, paths, r.emitted);
  return py::make_tuple(o.preset, o.representation, o.conservesMatter, report, gridState(o.height), gridState(o.erosion),
                        gridState(o.deposition), grid3State(o.density), grid3State(o.voxelErosion), grid3State(o.voxelDeposition),
                        grid3State(o.voxelMaterial), o.mesh.positions, o.mesh.triangles, o.vertexErosion, o.vertexDeposition,
                        o.sceneJson, o.flowRefreshes);
}

ErosionOutcome outcomeFromState(const py::tuple& t) {
  if (t.size() != 17) throw InputError("state", "is not the state of an ErosionResult");
  ErosionOutcome o;
  o.preset = t[0].cast<std::string>();
  o.representation = t[1].cast<std::string>();
  o.conservesMatter = t[2].cast<bool>();
  const auto r = t[3].cast<py::tuple>();
  o.report.detached = r[0].cast<double>();
  o.report.deposited = r[1].cast<double>();
  o.report.suspended = r[2].cast<double>();
  o.report.lost = r[3].cast<double>();
  o.report.notApplied = r[4].cast<double>();
  o.report.volumeBefore = r[5].cast<double>();
  o.report.volumeAfter = r[6].cast<double>();
  o.report.particles = r[7].cast<std::uint64_t>();
  o.report.steps = r[8].cast<std::uint64_t>();
  o.report.contacts = r[9].cast<std::uint64_t>();
  o.report.skippedEmissions = r[10].cast<std::uint64_t>();
  if (r.size() > 12) o.report.emitted = r[12].cast<double>();
  for (const auto& p : r[11].cast<py::list>()) {
    std::vector<Vec3> path;
    for (const auto& x : p.cast<py::list>()) {
      const auto q = x.cast<std::tuple<double, double, double>>();
      path.emplace_back(std::get<0>(q), std::get<1>(q), std::get<2>(q));
    }
    o.report.trajectories.push_back(std::move(path));
  }
  o.height = gridFromState<float>(t[4]);
  o.erosion = gridFromState<float>(t[5]);
  o.deposition = gridFromState<float>(t[6]);
  o.density = grid3FromState<float>(t[7]);
  o.voxelErosion = grid3FromState<float>(t[8]);
  o.voxelDeposition = grid3FromState<float>(t[9]);
  o.voxelMaterial = grid3FromState<float>(t[10]);
  o.mesh.positions = t[11].cast<std::vector<float>>();
  o.mesh.triangles = t[12].cast<std::vector<std::uint32_t>>();
  o.vertexErosion = t[13].cast<std::vector<float>>();
  o.vertexDeposition = t[14].cast<std::vector<float>>();
  o.sceneJson = t[15].cast<std::string>();
  o.flowRefreshes = t[16].cast<int>();
  return o;
}

// An ErosionResult from its fields as keyword arguments (the names of its properties), e.g.
// arrays read back from files; `report` and `scene` are dicts as the properties give them.
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

std::optional<Grid<float>> gridArg(const py::kwargs& kw, const char* name, const GridGeometry& placement) {
  if (!kw.contains(name) || kw[name].is_none()) return std::nullopt;
  const auto a = kw[name].cast<FloatArray>();
  if (a.ndim() != 2 || a.shape(0) != placement.ny || a.shape(1) != placement.nx)
    throw InputError(name, "must be a (ny, nx) array of the height's shape");
  Grid<float> g(placement);
  std::copy(a.data(), a.data() + g.size(), g.data());
  return g;
}

std::optional<Grid3<float>> grid3Arg(const py::kwargs& kw, const char* name, const std::optional<Grid3Geometry>& placement) {
  if (!kw.contains(name) || kw[name].is_none()) return std::nullopt;
  if (!placement) throw InputError(name, "needs voxel_origin and voxel_size");
  const auto a = kw[name].cast<FloatArray>();
  Grid3Geometry v = *placement;
  if (a.ndim() != 3) throw InputError(name, "must be an (nz, ny, nx) array");
  v.nz = static_cast<int>(a.shape(0));
  v.ny = static_cast<int>(a.shape(1));
  v.nx = static_cast<int>(a.shape(2));
  Grid3<float> g(v);
  std::copy(a.data(), a.data() + g.size(), g.data());
  return g;
}

std::vector<float> floatsArg(const py::kwargs& kw, const char* name) {
  if (!kw.contains(name) || kw[name].is_none()) return {};
  const auto a = kw[name].cast<FloatArray>();
  return {a.data(), a.data() + a.size()};
}

ErosionOutcome outcomeFromFields(const py::kwargs& kw) {
  static const char* known[] = {"preset",
                                "representation",
                                "report",
                                "scene",
                                "height",
                                "erosion",
                                "deposition",
                                "origin",
                                "cell_size",
                                "density",
                                "voxel_erosion",
                                "voxel_deposition",
                                "voxel_material",
                                "voxel_origin",
                                "voxel_size",
                                "mesh_vertices",
                                "mesh_faces",
                                "vertex_erosion",
                                "vertex_deposition",
                                "trajectories"};
  for (const auto& [k, v] : kw) {
    const std::string key = k.cast<std::string>();
    if (std::find_if(std::begin(known), std::end(known), [&](const char* n) { return key == n; }) == std::end(known))
      throw InputError(key, "is not a field of an ErosionResult");
  }
  ErosionOutcome o;
  o.preset = kw.contains("preset") ? kw["preset"].cast<std::string>() : "";
  o.representation = kw.contains("representation") ? kw["representation"].cast<std::string>() : "";
  if (kw.contains("scene") && !kw["scene"].is_none())
    o.sceneJson = py::isinstance<py::str>(kw["scene"])
                      ? kw["scene"].cast<std::string>()
                      : py::module_::import("json").attr("dumps")(kw["scene"], py::arg("indent") = 2).cast<std::string>();
  if (kw.contains("report") && !kw["report"].is_none()) {
    const auto r = kw["report"].cast<py::dict>();
    auto num = [&](const char* k) { return r.contains(k) ? r[k].cast<double>() : 0.0; };
    auto count = [&](const char* k) { return r.contains(k) ? r[k].cast<std::uint64_t>() : std::uint64_t(0); };
    o.report.detached = num("detached");
    o.report.deposited = num("deposited");
    o.report.emitted = num("emitted");
    o.report.suspended = num("suspended");
    o.report.lost = num("lost");
    o.report.notApplied = num("not_applied");
    o.report.volumeBefore = num("volume_before");
    o.report.volumeAfter = num("volume_after");
    o.report.particles = count("particles");
    o.report.steps = count("steps");
    o.report.contacts = count("contacts");
    o.report.skippedEmissions = count("skipped_emissions");
    o.conservesMatter = r.contains("conserves_matter") ? r["conserves_matter"].cast<bool>() : true;
    o.flowRefreshes = r.contains("flow_refreshes") ? r["flow_refreshes"].cast<int>() : 0;
  }
  if (kw.contains("height") && !kw["height"].is_none()) {
    const auto h = kw["height"].cast<FloatArray>();
    if (h.ndim() != 2) throw InputError("height", "must be a (ny, nx) array");
    const auto origin = kw.contains("origin") ? kw["origin"].cast<std::pair<double, double>>() : std::make_pair(0.0, 0.0);
    const auto cell = kw.contains("cell_size") ? kw["cell_size"].cast<std::pair<double, double>>() : std::make_pair(1.0, 1.0);
    o.height = fromNumpy<float>(h, "height", origin, cell);
    o.erosion = gridArg(kw, "erosion", o.height->geometry());
    o.deposition = gridArg(kw, "deposition", o.height->geometry());
  }
  std::optional<Grid3Geometry> voxels;
  if (kw.contains("voxel_origin") && !kw["voxel_origin"].is_none() && kw.contains("voxel_size") && !kw["voxel_size"].is_none()) {
    const auto p = kw["voxel_origin"].cast<std::tuple<double, double, double>>();
    voxels = Grid3Geometry{0, 0, 0, Vec3(std::get<0>(p), std::get<1>(p), std::get<2>(p)), kw["voxel_size"].cast<double>()};
  }
  o.density = grid3Arg(kw, "density", voxels);
  o.voxelErosion = grid3Arg(kw, "voxel_erosion", voxels);
  o.voxelDeposition = grid3Arg(kw, "voxel_deposition", voxels);
  o.voxelMaterial = grid3Arg(kw, "voxel_material", voxels);
  o.mesh.positions = floatsArg(kw, "mesh_vertices");
  if (kw.contains("mesh_faces") && !kw["mesh_faces"].is_none()) {
    const auto f = kw["mesh_faces"].cast<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>();
    const auto nv = static_cast<std::int64_t>(o.mesh.positions.size() / 3);
    for (py::ssize_t k = 0; k < f.size(); ++k) {
      const std::int64_t v = f.data()[k];
      if (v < 0 || v >= nv) throw InputError("mesh_faces", "index " + std::to_string(v) + " is not a vertex");
      o.mesh.triangles.push_back(static_cast<std::uint32_t>(v));
    }
  }
  o.vertexErosion = floatsArg(kw, "vertex_erosion");
  o.vertexDeposition = floatsArg(kw, "vertex_deposition");
  if (kw.contains("trajectories") && !kw["trajectories"].is_none())
    for (const auto& path : kw["trajectories"]) {
      const auto a = path.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
      std::vector<Vec3> p;
      for (py::ssize_t k = 0; k + 2 < a.size(); k += 3) p.emplace_back(a.data()[k], a.data()[k + 1], a.data()[k + 2]);
      o.report.trajectories.push_back(std::move(p));
    }
  return o;
}

}  // namespace

void bindErosionResult(py::module_& m) {
  using O = ErosionOutcome;
  py::class_<O>(m, "ErosionResult",
                "What an erosion run produced. Height-based representations fill height/erosion/deposition "
                "((ny, nx) float32 [m]); volumetric ones density/voxel_erosion/voxel_deposition ((nz, ny, nx) float32, "
                "fractions of a voxel); the \"mesh\" representation vertex_erosion/vertex_deposition (per vertex [m]). "
                "Every run has a triangle mesh of its surface. The arrays are views of the result (no copies).")
      .def(py::init(&outcomeFromFields), "An ErosionResult from its fields as keyword arguments (arrays read back from files)")
      .def_readonly("preset", &O::preset, "The preset's name")
      .def_readonly("representation", &O::representation,
                    "height_field, layered, density_voxels, binary_voxels, implicit or mesh")
      .def_property_readonly("report", &reportDict,
                             "The mass balance: detached, deposited, emitted, suspended, lost, not_applied, volume_before/after "
                             "[m^3], particles, steps, contacts, skipped_emissions, conserves_matter, balanced, flow_refreshes")
      .def_property_readonly(
          "scene", [](const O& o) { return py::module_::import("json").attr("loads")(o.sceneJson); },
          "The resolved erosion section (the preset with the scene's overrides), as a dict")
      .def_property_readonly(
          "height", [](py::object self) { return gridView(self.cast<const O&>().height, self); }, "Final heights (ny, nx) [m]")
      .def_property_readonly(
          "erosion", [](py::object self) { return gridView(self.cast<const O&>().erosion, self); }, "Height removed (ny, nx) [m]")
      .def_property_readonly(
          "deposition", [](py::object self) { return gridView(self.cast<const O&>().deposition, self); },
          "Height added (ny, nx) [m]")
      .def_property_readonly(
          "origin",
          [](const O& o) -> std::optional<std::pair<double, double>> {
            if (!o.height) return std::nullopt;
            return std::pair{o.height->geometry().origin.x, o.height->geometry().origin.y};
          },
          "World position of height sample (0, 0) [m]")
      .def_property_readonly(
          "cell_size",
          [](const O& o) -> std::optional<std::pair<double, double>> {
            if (!o.height) return std::nullopt;
            return std::pair{o.height->geometry().cellSize.x, o.height->geometry().cellSize.y};
          },
          "Spacing of the height samples [m]")
      .def_property_readonly(
          "density", [](py::object self) { return grid3View(self.cast<const O&>().density, self); },
          "Final density (nz, ny, nx) [0, 1]")
      .def_property_readonly(
          "voxel_erosion", [](py::object self) { return grid3View(self.cast<const O&>().voxelErosion, self); },
          "Density removed (nz, ny, nx)")
      .def_property_readonly(
          "voxel_deposition", [](py::object self) { return grid3View(self.cast<const O&>().voxelDeposition, self); },
          "Density added (nz, ny, nx)")
      .def_property_readonly(
          "voxel_material", [](py::object self) { return grid3View(self.cast<const O&>().voxelMaterial, self); },
          "Hardness per voxel (1 = reference rock), when the terrain has one")
      .def_property_readonly(
          "voxel_origin",
          [](const O& o) -> std::optional<std::tuple<double, double, double>> {
            if (!o.density) return std::nullopt;
            const Vec3 p = o.density->geometry().origin;
            return std::tuple{p.x, p.y, p.z};
          },
          "World position of voxel (0, 0, 0)'s centre [m]")
      .def_property_readonly(
          "voxel_size",
          [](const O& o) -> std::optional<double> {
            if (!o.density) return std::nullopt;
            return o.density->geometry().voxelSize;
          },
          "Edge of a voxel [m]")
      .def_property_readonly(
          "mesh_vertices",
          [](py::object self) {
            const O& o = self.cast<const O&>();
            return view(o.mesh.positions.data(), {static_cast<py::ssize_t>(o.mesh.positions.size() / 3), 3}, self);
          },
          "Vertices of the surface mesh (n, 3) float32 [m]")
      .def_property_readonly(
          "mesh_faces",
          [](py::object self) {
            const O& o = self.cast<const O&>();
            // Vertex indices are below 2^31 (limits::kMaxMeshTriangles): the uint32 values read as int32.
            return view(reinterpret_cast<const std::int32_t*>(o.mesh.triangles.data()),
                        {static_cast<py::ssize_t>(o.mesh.triangles.size() / 3), 3}, self);
          },
          "Triangles of the surface mesh (m, 3) int32, counter-clockwise seen from outside")
      .def_property_readonly(
          "vertex_erosion",
          [](py::object self) -> std::optional<py::array_t<float>> {
            const O& o = self.cast<const O&>();
            if (o.vertexErosion.empty()) return std::nullopt;
            return view(o.vertexErosion.data(), {static_cast<py::ssize_t>(o.vertexErosion.size())}, self);
          },
          "\"mesh\" representation: how far each vertex moved in [m]")
      .def_property_readonly(
          "vertex_deposition",
          [](py::object self) -> std::optional<py::array_t<float>> {
            const O& o = self.cast<const O&>();
            if (o.vertexDeposition.empty()) return std::nullopt;
            return view(o.vertexDeposition.data(), {static_cast<py::ssize_t>(o.vertexDeposition.size())}, self);
          },
          "\"mesh\" representation: how far each vertex moved out [m]")
      .def_property_readonly(
          "trajectories",
          [](const O& o) {
            std::vector<py::array_t<float>> paths;
            for (const auto& path : o.report.trajectories) {
              py::array_t<float> a({static_cast<py::ssize_t>(path.size()), py::ssize_t(3)});
              float* w = a.mutable_data();
              for (const Vec3& q : path) {
                *w++ = static_cast<float>(q.x);
                *w++ = static_cast<float>(q.y);
                *w++ = static_cast<float>(q.z);
              }
              paths.push_back(std::move(a));
            }
            return paths;
          },
          "Recorded particle paths, (k, 3) float32 each [m] (record_trajectories)")
      .def_property_readonly(
          "height_based", [](const O& o) { return o.height.has_value(); }, "True when the result is a height field")
      .def_property_readonly(
          "mesh_based", [](const O& o) { return !o.vertexErosion.empty(); }, "True for the \"mesh\" representation")
      .def(py::pickle([](const O& o) { return outcomeState(o); }, [](const py::tuple& t) { return outcomeFromState(t); }))
      .def("__repr__", [](const O& o) {
        return "<atoll.ErosionResult preset='" + o.preset + "' representation='" + o.representation + "'>";
      });

  m.def(
      "write_erosion_files",
      [](const O& o, const std::string& dir, const std::string& stem) {
        py::gil_scoped_release release;
        return io::writeErosionFiles(o, dir, stem);
      },
      py::arg("result"), py::arg("folder"), py::arg("stem"),
      "Writes <stem>.exr (height-based) or <stem>.vdb (volumetric), <stem>.ply and <stem>.erosion.json, all or none; "
      "returns their paths (the CLI's writer)");
}

}  // namespace Atoll::python
