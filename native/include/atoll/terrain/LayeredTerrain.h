#pragma once
/// @file LayeredTerrain.h
/// @brief Layered terrains (material stacks, thesis §5.5.2, eq. 5.12): per grid cell an ordered
/// stack of material layers from the bottom up, eroded from the top down and covered by sediment.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/terrain/ErodibleTerrain.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace Atoll::terrain {

/// @brief A ground material of a layered terrain.
struct Material {
  std::string name;       ///< for reports and export channel names (non-empty)
  double hardness = 1.0;  ///< resistance, > 0 (see ErodibleTerrain::hardness): 1 reference rock, larger harder
};

/// @brief One layer of a stack.
struct Layer {
  int material = 0;        ///< index into the terrain's materials
  double thickness = 0.0;  ///< [m], > 0 in a stack
};

/// @brief A layer spread over the whole grid, for construction: its material and its thickness
/// per cell [m] (>= 0; cells where it is 0 simply lack the layer).
struct LayerGrid {
  int material = 0;       ///< index into the terrain's materials
  Grid<float> thickness;  ///< same geometry as the base height [m]
};

/// @brief A layered terrain: over each sample (i, j) of a grid, a base height (the bottom of the
/// erodible matter) and a stack of layers from the bottom up; the surface is the base plus the
/// sum of the thicknesses. Geometry (inside, intersect, normal) is that of the bilinear surface
/// (HeightSurface). A change of volume Q removes or adds the height |Q| / cellArea * s(i, j) per
/// cell, with the shares s of eq. 5.12's kernel H(d) ~ sqrt(R^2 - d^2) normalised on the grid
/// exactly as for HeightFieldTerrain (so the change is exactly Q when there is matter). Removal
/// eats the top layer first and goes down the stack, stopping at the base; deposition adds
/// the sediment material on top, merged into the top layer when that is already sediment.
/// Thicknesses are double, so matter is conserved to double precision.
///
/// hardness(p) is the hardness of the material of the layer containing p.z in the cell nearest
/// p (the top layer when p is above the surface, the bottom layer below the base, 1 where the
/// stack is empty). The erosion does not scale by hardness inside applyChange(): the simulation
/// applies hardness to the amount it asks for.
///
/// Bounds: X and Y the grid's rectangle (sample centres), Z from the lowest base to the initial
/// highest surface + headroom (default: the grid's horizontal diagonal, at least 1 m).
class LayeredTerrain final : public ErodibleTerrain {
 public:
  /// @brief Stacks `layers` (bottom first) over `baseHeight` [m].
  /// @param materials the materials, indexed by id; hardness > 0, names non-empty.
  /// @param layers layer grids with the geometry of baseHeight, bottom first; in each cell the
  ///        layers with a positive thickness form the stack (consecutive equal materials merge).
  /// @param sedimentMaterial id of the material deposition lays down.
  /// @param headroom space above the highest surface inside bounds() [m], >= 0.
  /// @throws InputError on an empty (< 2 x 2) or non-finite base, a bad material, a layer grid
  ///         of another geometry, a negative or non-finite thickness, an unknown material id.
  LayeredTerrain(Grid<float> baseHeight, std::vector<Material> materials, const std::vector<LayerGrid>& layers,
                 int sedimentMaterial, std::optional<double> headroom = std::nullopt);

  /// @brief Value of topMaterialGrid() where a stack is empty.
  static constexpr std::uint32_t kNoMaterial = 0xFFFFFFFFu;

  double contactVolume(double radius) const override { return halfSphereVolume(radius); }
  Box3 bounds() const override { return bounds_; }
  /// @brief p.z < surface(p.x, p.y).
  bool inside(const Vec3& p) const override { return p.z < surface_.height(p.x, p.y); }
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override { return surface_.intersect(a, b); }
  Vec3 normal(const Vec3& p) const override { return surface_.normal(p); }
  /// @brief Hardness of the material at p (see the class comment).
  double hardness(const Vec3& p) const override;
  /// @brief Removes from the top of the stacks (volume < 0) or deposits sediment (volume > 0)
  /// [m^3]; returns the volume actually added (negative: removed) [m^3].
  /// @throws InputError on a non-finite centre or volume or a non-positive radius.
  double applyChange(const Vec3& center, double radius, double volume) override;
  /// @brief Matter within the change kernel around `center` [m^3] (see ErodibleTerrain).
  double matterNear(const Vec3& center, double radius, const Vec3& normal) const override;
  /// @brief See HeightSurface::changeReach.
  Vec3 changeReach(double radius) const override { return surface_.changeReach(radius); }
  /// @brief Sum of all layer thicknesses times cellArea [m^3].
  double matterVolume() const override;
  std::string name() const override { return "layered terrain"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief Bilinear surface height at world (x, y) [m].
  double surfaceHeight(double x, double y) const { return surface_.height(x, y); }
  /// @brief Surface heights per sample (base + stack) [m], as float.
  const Grid<float>& surface() const { return surface_.grid(); }
  /// @brief Base heights per sample [m].
  const Grid<float>& baseHeight() const { return base_; }
  /// @brief Per sample, the total height removed so far [m], >= 0.
  const Grid<float>& erosion() const { return erosion_; }
  /// @brief Per sample, the total height of sediment added so far [m], >= 0.
  const Grid<float>& deposition() const { return deposition_; }
  /// @brief The materials, indexed by id.
  const std::vector<Material>& materials() const { return materials_; }
  /// @brief Id of the deposited material.
  int sedimentMaterial() const { return sediment_; }
  /// @brief Area each sample stands for [m^2].
  double cellArea() const { return surface_.cellArea(); }
  /// @brief The shared surface geometry.
  const HeightSurface& heightSurface() const { return surface_; }

  /// @brief Number of layers in the stack of sample (i, j) (indices are not checked).
  int layerCount(int i, int j) const { return count_[cell(i, j)]; }
  /// @brief Layer `index` (0 = bottom) of the stack of sample (i, j) (indices are not checked).
  Layer layer(int i, int j, int index) const;
  /// @brief The stack of sample (i, j), bottom first.
  /// @throws InputError if (i, j) is outside the grid.
  std::vector<Layer> stack(int i, int j) const;
  /// @brief Material id of the top layer of sample (i, j), -1 if the stack is empty.
  /// @throws InputError if (i, j) is outside the grid.
  int topMaterial(int i, int j) const;
  /// @brief Total thickness of `material` in the stack of sample (i, j) [m].
  /// @throws InputError if (i, j) is outside the grid or the material is unknown.
  double materialThickness(int i, int j, int material) const;
  /// @brief Material id of the layer containing p (see hardness()), -1 if the stack is empty.
  int materialAt(const Vec3& p) const;
  /// @brief Top material id of every sample (kNoMaterial where empty), e.g. for an EXR channel.
  Grid<std::uint32_t> topMaterialGrid() const;
  /// @brief Thickness of `material` in every sample [m].
  /// @throws InputError if the material is unknown.
  Grid<float> materialThicknessGrid(int material) const;

 private:
  std::size_t cell(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(base_.nx()) + static_cast<std::size_t>(i);
  }
  void checkCell(int i, int j) const;
  void checkMaterial(int material, const std::string& field) const;
  float stackTop(std::size_t c) const;

  Grid<float> base_;
  std::vector<Material> materials_;
  int sediment_ = 0;
  int stride_ = 1;                      // layer slots per cell
  std::vector<std::int32_t> material_;  // [cell * stride + layer]
  std::vector<double> thickness_;       // [cell * stride + layer], m
  std::vector<std::uint8_t> count_;     // layers per cell
  HeightSurface surface_;
  Grid<float> erosion_, deposition_;
  Box3 bounds_;
};

}  // namespace Atoll::terrain
