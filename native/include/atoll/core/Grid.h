#pragma once
/// @file Grid.h
/// @brief Regular 2D grids of samples over the terrain plane.
#include <cstddef>
#include <vector>

#include "atoll/core/Vec2.h"

namespace Atoll {

/// @brief Where the samples of a 2D grid lie in the world.
/// Sample (i, j) sits at origin + (i * cellSize.x, j * cellSize.y); i runs along X, j along Y.
struct GridGeometry {
  int nx = 0;           ///< samples along X
  int ny = 0;           ///< samples along Y
  Vec2 origin;          ///< world position of sample (0, 0) [m]
  Vec2 cellSize{1, 1};  ///< spacing between samples [m]

  /// @brief World position of sample (i, j) [m].
  Vec2 position(int i, int j) const { return {origin.x + i * cellSize.x, origin.y + j * cellSize.y}; }
  /// @brief Number of samples.
  std::size_t count() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
};

/// @brief A dense row-major 2D array: value (i, j) is at index j * nx + i.
template <class T>
class Grid {
 public:
  Grid() = default;
  explicit Grid(const GridGeometry& g, T fill = T{}) : geometry_(g), values_(g.count(), fill) {}

  const GridGeometry& geometry() const { return geometry_; }
  int nx() const { return geometry_.nx; }
  int ny() const { return geometry_.ny; }
  T& operator()(int i, int j) { return values_[index(i, j)]; }
  const T& operator()(int i, int j) const { return values_[index(i, j)]; }
  T* data() { return values_.data(); }
  const T* data() const { return values_.data(); }
  std::size_t size() const { return values_.size(); }
  std::vector<T>& values() { return values_; }
  const std::vector<T>& values() const { return values_; }

 private:
  std::size_t index(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(geometry_.nx) + static_cast<std::size_t>(i);
  }
  GridGeometry geometry_;
  std::vector<T> values_;
};

}  // namespace Atoll
