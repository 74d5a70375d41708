#pragma once
/// @file MeshTerrain.h
/// @brief Any triangle mesh as an erodible terrain, through Embree ray queries: a closed solid
/// (a rock, an arch, an island with its underside) or an open sheet whose normals face the air
/// (a sculpted landscape). Erosion moves its vertices along their normals, so the mesh keeps
/// its topology -- and an artist's UVs, materials and modifiers.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/TriangleMesh.h"
#include "atoll/core/Vec3.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::terrain {

namespace detail {
class EmbreeScene;
struct FootprintVertex;  // a vertex a change moves (MeshTerrain.cpp)
}  // namespace detail

/// @brief A triangle mesh terrain. Ground is the side the triangles' normals (counter-clockwise
/// winding) point away from.
///
/// inside(p): the first triangle met by a ray from p (going up, slightly tilted so it does not
/// graze edges) is seen from its back. intersect: an Embree segment query; the hit is nudged
/// 1e-6 of the mesh's size past the surface. normal(p): the normal of the triangle below p (+Z
/// if none). Bounds: the mesh's box grown by 5 % of its diagonal around, plus half its height
/// (at least 1 m) above for emitters.
///
/// applyChange (eq. 5.11's half-sphere kernel on vertices): every vertex v within R of the
/// centre moves along the footprint's mean normal n (the w-weighted sum of the vertices' area
/// vectors) by s w_v, w_v = sqrt(1 - (d/R)^2), with s = Q / sum(w_v A_v) (A_v: a third of the
/// area of v's triangles seen along n, 0 if it faces away) so that the volume changes by Q to
/// first order. A change is scaled down as a whole until no vertex moves more than a quarter of
/// its shortest initial edge, and halved (up to 4 times, then dropped) while it would turn a
/// triangle over: no folds, no spikes. The returned volume is
/// the exact change of matterVolume(), so what the cap or a coarse mesh leaves out is reported
/// as not applied. Changes are applied one at a time (shared normals); the BVH is refitted in
/// changesApplied(). No vertex within R: nothing changes (a mesh must be finer than the
/// particles' radius).
///
/// matterVolume: sum over triangles of their projected area times their mean height above the
/// mesh's lowest point (the divergence theorem along Z): the enclosed volume of a closed mesh;
/// for an open sheet, the volume between it and the horizontal plane through its lowest point.
/// matterNear: the part of the ball below a locally flat surface that lies before the mesh's far
/// side (a ray inwards from the contact): pi (R^2 h - h^3 / 3) for a thickness h <= R, half
/// the ball for thicker ground -- a thin wall is not eaten through in one contact.
class MeshTerrain final : public ErodibleTerrain {
 public:
  /// @brief Takes a triangle mesh [m]. Every edge must belong to one triangle (a border) or to
  /// two with opposite directions (consistently oriented, manifold); a closed mesh must enclose a
  /// positive volume (normals outwards), an open one must face up on the whole.
  /// @throws InputError naming the problem (empty, non-finite vertex, bad index, degenerate
  ///         mesh, an edge shared by three triangles or twice in the same direction, inside out);
  ///         IoError if Embree cannot be loaded.
  explicit MeshTerrain(TriangleMesh mesh);
  ~MeshTerrain() override;

  double contactVolume(double radius) const override { return halfSphereVolume(radius); }
  Box3 bounds() const override { return bounds_; }
  bool inside(const Vec3& p) const override;
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override;
  Vec3 normal(const Vec3& p) const override;
  double matterNear(const Vec3& center, double radius, const Vec3& normal) const override;
  double applyChange(const Vec3& center, double radius, double volume) override;
  void changesApplied() override;
  double matterVolume() const override;
  std::string name() const override { return "triangle mesh"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief The mesh as it is now [m] (same vertices and triangles as given, moved).
  TriangleMesh mesh() const;
  /// @brief True if the mesh has no border edge.
  bool closed() const { return closed_; }
  /// @brief Per vertex, how far it moved inwards (erosion) so far [m], >= 0.
  const std::vector<float>& vertexErosion() const { return erosion_; }
  /// @brief Per vertex, how far it moved outwards (deposition) so far [m], >= 0.
  const std::vector<float>& vertexDeposition() const { return deposition_; }

 private:
  Vec3 vertex(std::size_t v) const { return positions_[v] + origin_; }
  Vec3 triangleNormal(std::uint32_t t) const;  // unit, counter-clockwise
  double triangleVolume(std::size_t t) const;  // projected area times mean height above zRef_
  void rebuildBuckets();
  // Steps of the constructor, once positions_ and triangles_ are set.
  void checkOrientation() const;                        // normals outwards, or up for an open mesh
  double buildVertexTables();                           // vertex -> triangles, maxStep_; returns the mean edge [m]
  void placeBuckets(const Box3& box, double meanEdge);  // bounds_ and the bucket grid over `box`
  // Steps of applyChange (c relative to origin_).
  void gatherFootprint(const Vec3& c, double radius, std::vector<detail::FootprintVertex>& near,
                       std::vector<std::uint32_t>& touched) const;
  double scaleOfChange(const std::vector<detail::FootprintVertex>& near, double volume, double sum) const;
  bool moveWithoutFolds(const std::vector<detail::FootprintVertex>& near, const std::vector<Vec3>& start,
                        const std::vector<std::uint32_t>& touched, const std::vector<Vec3>& before, double scale);
  void recordMoves(const std::vector<detail::FootprintVertex>& near, const std::vector<Vec3>& start);

  std::vector<Vec3> positions_;  // relative to origin_ (precision of the float BVH)
  std::vector<std::uint32_t> triangles_;
  Vec3 origin_{0.0};
  double zRef_ = 0.0;                                                 // lowest point, relative to origin_
  std::vector<std::uint32_t> vertexTriangleStart_, vertexTriangles_;  // vertex -> triangles (CSR)
  std::vector<double> maxStep_;                                       // per vertex, largest move per change [m]
  std::vector<float> erosion_, deposition_;
  bool closed_ = false;
  double size_ = 1.0;  // the mesh's diagonal [m]
  Box3 bounds_;
  // Vertices bucketed on a uniform grid (as they were at the last rebuild).
  double bucketSize_ = 1.0;
  int bucketsX_ = 1, bucketsY_ = 1, bucketsZ_ = 1;
  Vec3 bucketOrigin_{0.0};
  std::vector<std::uint32_t> bucketStart_, bucketVertices_;
  double movedSinceRebuild_ = 0.0;  // largest accumulated move of a vertex since then [m]
  std::vector<double> moved_;       // per vertex, move since the last rebuild [m]
  std::unique_ptr<detail::EmbreeScene> scene_;
  bool dirty_ = false;
};

}  // namespace Atoll::terrain
