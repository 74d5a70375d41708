/// @file LayeredTerrain.cpp
/// @brief Material stacks eroded from the top down and covered by sediment (eq. 5.12).
#include "atoll/terrain/LayeredTerrain.h"

#include <cmath>
#include <limits>
#include <utility>

#include "atoll/core/Error.h"

namespace Atoll::terrain {
namespace {

constexpr double kEmptyLayer = 1e-12;  // thinner layers are dropped [m]

bool sameGeometry(const GridGeometry& a, const GridGeometry& b) {
  return a.nx == b.nx && a.ny == b.ny && a.origin == b.origin && a.cellSize == b.cellSize;
}

}  // namespace

LayeredTerrain::LayeredTerrain(Grid<float> baseHeight, std::vector<Material> materials, const std::vector<LayerGrid>& layers,
                               int sedimentMaterial, std::optional<double> headroom)
    : base_(std::move(baseHeight)), materials_(std::move(materials)), sediment_(sedimentMaterial) {
  validateHeightGrid(base_, "baseHeight");
  if (materials_.empty()) throw InputError("materials", "at least one material is needed");
  for (std::size_t m = 0; m < materials_.size(); ++m) {
    const std::string field = "materials[" + std::to_string(m) + "]";
    if (materials_[m].name.empty()) throw InputError(field + ".name", "material name is empty");
    if (!(std::isfinite(materials_[m].hardness) && materials_[m].hardness > 0.0)) {
      throw InputError(field + ".hardness",
                       "hardness must be positive and finite, got " + std::to_string(materials_[m].hardness));
    }
  }
  checkMaterial(sediment_, "sedimentMaterial");
  if (layers.size() > 254) {
    throw InputError("layers", "at most 254 layers, got " + std::to_string(layers.size()));
  }
  const GridGeometry& g = base_.geometry();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const std::string field = "layers[" + std::to_string(l) + "]";
    checkMaterial(layers[l].material, field + ".material");
    if (!sameGeometry(layers[l].thickness.geometry(), g) || layers[l].thickness.size() != g.count()) {
      throw InputError(field + ".thickness", "thickness grid is " + std::to_string(layers[l].thickness.nx()) + " x " +
                                                 std::to_string(layers[l].thickness.ny()) +
                                                 " or placed differently; the base is " + std::to_string(g.nx) + " x " +
                                                 std::to_string(g.ny));
    }
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const float t = layers[l].thickness(i, j);
        if (!(std::isfinite(t) && t >= 0.0f)) {
          throw InputError(field + ".thickness", "thickness at (" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                                                     std::to_string(t) + ", not finite and >= 0");
        }
      }
    }
  }
  // Build the stacks; one spare slot per cell holds the sediment layer a deposit may add.
  const std::size_t cells = g.count();
  count_.assign(cells, 0);
  int maxLayers = 0;
  for (std::size_t c = 0; c < cells; ++c) {
    int n = 0, last = -1;
    for (const LayerGrid& lg : layers) {
      if (lg.thickness.values()[c] > 0.0f && lg.material != last) ++n, last = lg.material;
    }
    maxLayers = std::max(maxLayers, n);
  }
  stride_ = maxLayers + 1;
  material_.assign(cells * stride_, -1);
  thickness_.assign(cells * stride_, 0.0);
  for (std::size_t c = 0; c < cells; ++c) {
    int n = 0;
    for (const LayerGrid& lg : layers) {
      const double t = lg.thickness.values()[c];
      if (!(t > 0.0)) continue;
      if (n > 0 && material_[c * stride_ + n - 1] == lg.material) {
        thickness_[c * stride_ + n - 1] += t;
      } else {
        material_[c * stride_ + n] = lg.material;
        thickness_[c * stride_ + n] = t;
        ++n;
      }
    }
    count_[c] = static_cast<std::uint8_t>(n);
  }
  Grid<float> top(g);
  for (std::size_t c = 0; c < cells; ++c) top.values()[c] = stackTop(c);
  validateHeightGrid(top, "surface");
  surface_ = HeightSurface(std::move(top));
  double headroomValue = std::max(1.0, surface_.diagonal());
  if (headroom) {
    if (!(std::isfinite(*headroom) && *headroom >= 0.0)) {
      throw InputError("headroom", "headroom must be finite and >= 0, got " + std::to_string(*headroom));
    }
    headroomValue = *headroom;
  }
  float lowest = std::numeric_limits<float>::infinity();
  for (float b : base_.values()) lowest = std::min(lowest, b);
  erosion_ = Grid<float>(g, 0.0f);
  deposition_ = Grid<float>(g, 0.0f);
  bounds_.min = Vec3(surface_.minX(), surface_.minY(), lowest);
  bounds_.max = Vec3(surface_.maxX(), surface_.maxY(), double(surface_.maxHeight()) + headroomValue);
}

void LayeredTerrain::checkCell(int i, int j) const {
  if (i < 0 || j < 0 || i >= base_.nx() || j >= base_.ny()) {
    throw InputError("cell", "(" + std::to_string(i) + ", " + std::to_string(j) + ") is outside the " +
                                 std::to_string(base_.nx()) + " x " + std::to_string(base_.ny()) + " grid");
  }
}

void LayeredTerrain::checkMaterial(int material, const std::string& field) const {
  if (material < 0 || material >= static_cast<int>(materials_.size())) {
    throw InputError(field, "unknown material id " + std::to_string(material) + " (there are " +
                                std::to_string(materials_.size()) + " materials)");
  }
}

float LayeredTerrain::stackTop(std::size_t c) const {
  double z = base_.values()[c];
  for (int l = 0; l < count_[c]; ++l) z += thickness_[c * stride_ + l];
  return static_cast<float>(z);
}

Layer LayeredTerrain::layer(int i, int j, int index) const {
  const std::size_t s = cell(i, j) * stride_ + index;
  return {material_[s], thickness_[s]};
}

std::vector<Layer> LayeredTerrain::stack(int i, int j) const {
  checkCell(i, j);
  std::vector<Layer> out;
  for (int l = 0; l < layerCount(i, j); ++l) out.push_back(layer(i, j, l));
  return out;
}

int LayeredTerrain::topMaterial(int i, int j) const {
  checkCell(i, j);
  const std::size_t c = cell(i, j);
  return count_[c] > 0 ? material_[c * stride_ + count_[c] - 1] : -1;
}

double LayeredTerrain::materialThickness(int i, int j, int material) const {
  checkCell(i, j);
  checkMaterial(material, "material");
  const std::size_t c = cell(i, j);
  double t = 0.0;
  for (int l = 0; l < count_[c]; ++l) {
    if (material_[c * stride_ + l] == material) t += thickness_[c * stride_ + l];
  }
  return t;
}

int LayeredTerrain::materialAt(const Vec3& p) const {
  const GridGeometry& g = base_.geometry();
  const double fx = (p.x - g.origin.x) / g.cellSize.x, fy = (p.y - g.origin.y) / g.cellSize.y;
  // Nearest sample; max(0, min(v, hi)) also maps NaN to 0.
  const int i = static_cast<int>(std::max(0.0, std::min(std::round(fx), double(g.nx - 1))));
  const int j = static_cast<int>(std::max(0.0, std::min(std::round(fy), double(g.ny - 1))));
  const std::size_t c = cell(i, j);
  const int n = count_[c];
  if (n == 0) return -1;
  double z = base_.values()[c];
  for (int l = 0; l < n; ++l) {
    z += thickness_[c * stride_ + l];
    if (p.z < z) return material_[c * stride_ + l];
  }
  return material_[c * stride_ + n - 1];
}

double LayeredTerrain::hardness(const Vec3& p) const {
  const int m = materialAt(p);
  return m < 0 ? 1.0 : materials_[m].hardness;
}

double LayeredTerrain::applyChange(const Vec3& center, double radius, double volume) {
  validateChange(center, radius, volume);
  if (volume == 0.0) return 0.0;
  thread_local std::vector<KernelCell> cells;  // per thread: changes in disjoint tiles run concurrently
  if (!surface_.kernel(center, radius, cells)) return 0.0;
  const double scale = std::abs(volume) / surface_.cellArea();
  float* top = surface_.data();
  float* ero = erosion_.data();
  float* dep = deposition_.data();
  double applied = 0.0;  // [m], summed over samples
  for (const KernelCell& kc : cells) {
    const std::size_t c = kc.index;
    const double dz = scale * kc.share;
    int n = count_[c];
    if (volume < 0.0) {
      double removed = 0.0;
      while (removed < dz && n > 0) {
        double& t = thickness_[c * stride_ + n - 1];
        const double need = dz - removed;
        if (t <= need + kEmptyLayer) {  // the top layer goes entirely
          removed += t;
          t = 0.0;
          material_[c * stride_ + n - 1] = -1;
          --n;
        } else {
          t -= need;
          removed = dz;
        }
      }
      applied -= removed;
      ero[c] += static_cast<float>(removed);
    } else {
      if (n > 0 && material_[c * stride_ + n - 1] == sediment_) {
        thickness_[c * stride_ + n - 1] += dz;
      } else if (n < stride_) {
        material_[c * stride_ + n] = sediment_;
        thickness_[c * stride_ + n] = dz;
        ++n;
      } else {
        thickness_[c * stride_ + n - 1] += dz;  // unreachable: a stack gains a layer only on a non-sediment top
      }
      applied += dz;
      dep[c] += static_cast<float>(dz);
    }
    count_[c] = static_cast<std::uint8_t>(n);
    top[c] = stackTop(c);
    surface_.raiseMax(top[c]);
  }
  return applied * surface_.cellArea();
}

double LayeredTerrain::matterVolume() const {
  double sum = 0.0;
  for (std::size_t c = 0; c < count_.size(); ++c) {
    for (int l = 0; l < count_[c]; ++l) sum += thickness_[c * stride_ + l];
  }
  return sum * surface_.cellArea();
}

Grid<std::uint32_t> LayeredTerrain::topMaterialGrid() const {
  Grid<std::uint32_t> out(base_.geometry(), kNoMaterial);
  for (std::size_t c = 0; c < count_.size(); ++c) {
    if (count_[c] > 0) out.values()[c] = static_cast<std::uint32_t>(material_[c * stride_ + count_[c] - 1]);
  }
  return out;
}

Grid<float> LayeredTerrain::materialThicknessGrid(int material) const {
  checkMaterial(material, "material");
  Grid<float> out(base_.geometry(), 0.0f);
  for (std::size_t c = 0; c < count_.size(); ++c) {
    double t = 0.0;
    for (int l = 0; l < count_[c]; ++l) {
      if (material_[c * stride_ + l] == material) t += thickness_[c * stride_ + l];
    }
    out.values()[c] = static_cast<float>(t);
  }
  return out;
}

}  // namespace Atoll::terrain

namespace Atoll::terrain {

double LayeredTerrain::matterNear(const Vec3& center, double radius, const Vec3& /*normal*/) const {
  thread_local std::vector<KernelCell> cells;
  if (!surface_.kernel(center, radius, cells)) return 0.0;
  const float* top = surface_.grid().data();
  const float* bottom = base_.data();
  double sum = 0.0;
  for (const KernelCell& c : cells) sum += std::max(0.0, double(top[c.index]) - double(bottom[c.index]));
  return sum * surface_.cellArea();
}

TerrainState LayeredTerrain::state(const Grid3Geometry&) const {
  TerrainState s;
  s.height = surface();
  s.erosion = erosion();
  s.deposition = deposition();
  return s;
}

}  // namespace Atoll::terrain
