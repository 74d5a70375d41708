#pragma once
// numpy <-> Grid conversions shared by the binding files.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/core/Limits.h"

namespace Atoll::python {

namespace py = pybind11;

/// @brief Hands a grid's values to numpy as a (ny, nx) array without copying.
template <class T>
py::array_t<T> toNumpy(Grid<T>&& grid) {
  auto* owned = new std::vector<T>(std::move(grid.values()));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({grid.ny(), grid.nx()}, owned->data(), free);
}

/// @brief A numpy view of the values at `data`, shaped `shape`, without a copy: `owner` (the
/// bound result object holding the values) stays alive as long as the array does.
template <class T>
py::array_t<T> view(const T* data, std::vector<py::ssize_t> shape, const py::object& owner) {
  return py::array_t<T>(std::move(shape), data, owner);
}

/// @brief Copies a (ny, nx) numpy array into a grid with the given placement.
template <class T>
Grid<T> fromNumpy(const py::array_t<T, py::array::c_style | py::array::forcecast>& a, const std::string& name,
                  std::pair<double, double> origin, std::pair<double, double> cell) {
  if (a.ndim() != 2) throw InputError(name, "must be a 2D array (ny, nx), got " + std::to_string(a.ndim()) + " dimensions");
  GridGeometry g;
  g.ny = static_cast<int>(a.shape(0));
  g.nx = static_cast<int>(a.shape(1));
  if (g.nx < 2 || g.ny < 2) throw InputError(name, "must be at least 2x2");
  if (double(g.nx) * g.ny > limits::kMaxGridSamples || g.nx > limits::kMaxGridSide || g.ny > limits::kMaxGridSide)
    throw InputError(name, "is " + std::to_string(a.shape(1)) + " x " + std::to_string(a.shape(0)) + "; at most " +
                               std::to_string(limits::kMaxGridSide) + " per side");
  limits::requirePoint(Vec2{origin.first, origin.second}, "origin");
  limits::requireLength(cell.first, "cell_size[0]");
  limits::requireLength(cell.second, "cell_size[1]");
  g.origin = {origin.first, origin.second};
  g.cellSize = {cell.first, cell.second};
  if (!(g.cellSize.x > 0) || !(g.cellSize.y > 0)) throw InputError("cell_size", "must be positive");
  Grid<T> grid(g);
  std::copy(a.data(), a.data() + grid.size(), grid.data());
  return grid;
}

/// @brief A grid as picklable state: its placement and its values as bytes (none for an absent grid).
template <class T>
py::object gridState(const std::optional<Grid<T>>& g) {
  if (!g) return py::none();
  const GridGeometry& q = g->geometry();
  return py::make_tuple(q.nx, q.ny, q.origin.x, q.origin.y, q.cellSize.x, q.cellSize.y,
                        py::bytes(reinterpret_cast<const char*>(g->data()), g->size() * sizeof(T)));
}

/// @brief The grid of gridState's state; InputError if the values do not fit its size.
template <class T>
std::optional<Grid<T>> gridFromState(const py::object& s) {
  if (s.is_none()) return std::nullopt;
  const auto t = s.cast<py::tuple>();
  GridGeometry q{
      t[0].cast<int>(), t[1].cast<int>(), {t[2].cast<double>(), t[3].cast<double>()}, {t[4].cast<double>(), t[5].cast<double>()}};
  Grid<T> g(q);
  const std::string bytes = t[6].cast<std::string>();
  if (bytes.size() != g.size() * sizeof(T)) throw InputError("state", "a grid's values do not match its size");
  std::memcpy(g.data(), bytes.data(), bytes.size());
  return g;
}

}  // namespace Atoll::python
