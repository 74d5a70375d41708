#pragma once
/// @file EmbreeScene.h
/// @brief Private: one Embree triangle scene (device, BVH, vertex buffer) behind a small API,
/// through the run-time loaded library of EmbreeLibrary.h.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

namespace Atoll::terrain::detail {

/// @brief A triangle mesh in an Embree BVH. Ray queries are safe from many threads at once;
/// moving vertices (vertices() then refit()) is not, and must not overlap queries.
class EmbreeScene {
 public:
  /// @brief Copies `vertexCount` float xyz positions and `triangleCount` index triples.
  /// `movable`: the vertices will move (a refittable BVH).
  /// @throws IoError if Embree cannot be loaded or fails (the message says where).
  EmbreeScene(const float* positions, std::size_t vertexCount, const std::uint32_t* triangles, std::size_t triangleCount,
              bool movable);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  /// @brief Where a ray first meets a triangle: its parameter along the ray and the triangle.
  struct Hit {
    float t;
    std::uint32_t triangle;
  };
  /// @brief First triangle hit by org + t dir, tnear <= t <= tfar (both sides of triangles).
  std::optional<Hit> firstHit(const float org[3], const float dir[3], float tnear, float tfar) const;
  /// @brief True if anything lies on org + t dir, tnear <= t <= tfar.
  bool occluded(const float org[3], const float dir[3], float tnear, float tfar) const;
  /// @brief The shared vertex buffer (xyz floats), to change before refit().
  float* vertices();
  /// @brief Rebuilds the BVH around moved vertices.
  /// @throws IoError if Embree fails.
  void refit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace Atoll::terrain::detail
