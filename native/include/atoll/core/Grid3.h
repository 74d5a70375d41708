#pragma once
/// @file Grid3.h
/// @brief Regular 3D grids of samples (voxels), dense, x fastest.
#include <cstddef>
#include <vector>

#include "atoll/core/Vec3.h"

namespace Atoll {

/// @brief Where the samples of a 3D grid lie: sample (i, j, k) at origin + (i, j, k) * voxelSize.
struct Grid3Geometry {
  int nx = 0, ny = 0, nz = 0;
  Vec3 origin{0.0};      ///< world position of sample (0, 0, 0) [m]
  double voxelSize = 1;  ///< spacing [m]

  Vec3 position(int i, int j, int k) const { return origin + Vec3(i, j, k) * voxelSize; }
  std::size_t count() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(ny) + std::size_t(j)) * std::size_t(nx) + std::size_t(i);
  }
  bool contains(int i, int j, int k) const { return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz; }
};

/// @brief Dense 3D array; value (i, j, k) at index (k * ny + j) * nx + i.
template <class T>
class Grid3 {
 public:
  Grid3() = default;
  explicit Grid3(const Grid3Geometry& g, T fill = T{}) : geometry_(g), values_(g.count(), fill) {}
  const Grid3Geometry& geometry() const { return geometry_; }
  T& operator()(int i, int j, int k) { return values_[geometry_.index(i, j, k)]; }
  const T& operator()(int i, int j, int k) const { return values_[geometry_.index(i, j, k)]; }
  T* data() { return values_.data(); }
  const T* data() const { return values_.data(); }
  std::size_t size() const { return values_.size(); }
  std::vector<T>& values() { return values_; }
  const std::vector<T>& values() const { return values_; }

 private:
  Grid3Geometry geometry_;
  std::vector<T> values_;
};

}  // namespace Atoll
