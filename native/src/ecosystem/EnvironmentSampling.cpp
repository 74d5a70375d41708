#include "EnvironmentSampling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "atoll/ecosystem/Variables.h"

namespace Atoll::ecosystem::detail {
namespace {

// Central difference of a grid along X and Y at (i, j), one-sided at the borders [unit/m].
template <class T>
Vec2 gradientAt(const Grid<T>& g, int i, int j) {
  const GridGeometry& geo = g.geometry();
  const int i0 = std::max(0, i - 1), i1 = std::min(geo.nx - 1, i + 1);
  const int j0 = std::max(0, j - 1), j1 = std::min(geo.ny - 1, j + 1);
  const double gx = i1 > i0 ? (double(g(i1, j)) - double(g(i0, j))) / ((i1 - i0) * geo.cellSize.x) : 0.0;
  const double gy = j1 > j0 ? (double(g(i, j1)) - double(g(i, j0))) / ((j1 - j0) * geo.cellSize.y) : 0.0;
  return {gx, gy};
}

Vec3 planar(Vec2 v) { return {v.x, v.y, 0.0}; }

// f(j) for every row j of a grid, rows shared among the threads (each row written by one).
template <class F>
void forEachRow(int rows, const F& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j != r.end(); ++j) f(j);
  });
}

// Bilinear weights of a world point on a grid: the four samples and their weights.
struct Stencil {
  std::size_t k[4];
  double w[4];
};

Stencil stencilOf(const GridGeometry& g, Vec2 p) {
  const double fx = std::clamp((p.x - g.origin.x) / g.cellSize.x, 0.0, double(g.nx - 1));
  const double fy = std::clamp((p.y - g.origin.y) / g.cellSize.y, 0.0, double(g.ny - 1));
  const int i = std::min(static_cast<int>(fx), std::max(0, g.nx - 2));
  const int j = std::min(static_cast<int>(fy), std::max(0, g.ny - 2));
  const int i1 = std::min(i + 1, g.nx - 1), j1 = std::min(j + 1, g.ny - 1);
  const double tx = fx - i, ty = fy - j;
  auto at = [&](int a, int b) {
    return static_cast<std::size_t>(b) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(a);
  };
  return {{at(i, j), at(i1, j), at(i, j1), at(i1, j1)}, {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty}};
}

template <class T>
T blend(const std::vector<T>& v, const Stencil& s) {
  return v[s.k[0]] * s.w[0] + v[s.k[1]] * s.w[1] + v[s.k[2]] * s.w[2] + v[s.k[3]] * s.w[3];
}

}  // namespace

Bindings SampledVariables::bind(double waterLevel, double time, double age) const {
  const std::size_t materialCount = materials.size(), typeCount = typeDistance.size();
  Bindings b(kBuiltinVariableCount + 2 * materialCount + 3 * typeCount);
  b.vectors(variableIndex(Builtin::Position), position.data());
  b.scalars(variableIndex(Builtin::X), x.data());
  b.scalars(variableIndex(Builtin::Y), y.data());
  b.scalars(variableIndex(Builtin::Height), height.data());
  b.scalars(variableIndex(Builtin::Depth), depth.data());
  b.scalars(variableIndex(Builtin::Slope), slope.data());
  b.vectors(variableIndex(Builtin::Normal), normal.data());
  b.vectors(variableIndex(Builtin::Gradient), gradient.data());
  b.constant(variableIndex(Builtin::WaterLevel), waterLevel);
  b.vectors(variableIndex(Builtin::Current), current.data());
  b.scalars(variableIndex(Builtin::Speed), speed.data());
  b.constant(variableIndex(Builtin::Time), time);
  b.constant(variableIndex(Builtin::Age), age);
  b.scalars(variableIndex(Builtin::Temperature), temperature.data());
  for (std::size_t m = 0; m < materialCount; ++m) {
    b.scalars(materialVariable(m), materials[m].data());
    b.vectors(materialGradientVariable(m), materialGradients[m].data());
  }
  for (std::size_t t = 0; t < typeCount; ++t) {
    b.scalars(typeDistanceVariable(materialCount, t), typeDistance[t].data());
    b.vectors(typeDirectionVariable(materialCount, t), typeDirection[t].data());
    b.scalars(typeInsideVariable(materialCount, t), typeInside[t].data());
  }
  return b;
}

SampledVariables sampleGrid(const Environment& env, const std::vector<SkeletonField>& fields, double temperatureLapse) {
  const Grid<float>& h = env.heights;
  const GridGeometry& g = h.geometry();
  SampledVariables s;
  s.count = g.count();
  const std::size_t n = s.count;
  s.position.resize(n);
  s.normal.resize(n);
  s.gradient.resize(n);
  s.current.resize(n);
  s.x.resize(n);
  s.y.resize(n);
  s.height.resize(n);
  s.depth.resize(n);
  s.slope.resize(n);
  s.speed.resize(n);
  s.temperature.resize(n);
  s.surfaceTemperature = env.temperature;
  s.temperatureLapse = temperatureLapse;
  const bool currents = env.currents.size() == n;
  s.materials.resize(env.materials.size());
  s.materialGradients.resize(env.materials.size());
  for (std::size_t m = 0; m < env.materials.size(); ++m) {
    s.materials[m] = env.materials[m].values();
    s.materialGradients[m].resize(n);
  }
  forEachRow(g.ny, [&](int j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * g.nx + i;
      const Vec2 at = g.position(i, j);
      const Vec2 grad = gradientAt(h, i, j);
      const double height = h(i, j);
      s.position[k] = {at.x, at.y, height};
      s.x[k] = at.x;
      s.y[k] = at.y;
      s.height[k] = height;
      s.depth[k] = env.waterLevel - height;
      s.temperature[k] = env.temperature - temperatureLapse * std::max(0.0, s.depth[k]);
      s.slope[k] = Atoll::length(grad);
      s.gradient[k] = planar(grad);
      s.normal[k] = glm::normalize(Vec3(-grad.x, -grad.y, 1.0));
      const Vec2 w = currents ? env.currents(i, j) : Vec2{};
      s.current[k] = planar(w);
      s.speed[k] = Atoll::length(w);
    }
    for (std::size_t m = 0; m < env.materials.size(); ++m) {
      for (int i = 0; i < g.nx; ++i)
        s.materialGradients[m][static_cast<std::size_t>(j) * g.nx + i] = planar(gradientAt(env.materials[m], i, j));
    }
  });
  s.typeDistance.resize(fields.size());
  s.typeInside.resize(fields.size());
  s.typeDirection.resize(fields.size());
  for (std::size_t t = 0; t < fields.size(); ++t) sampleTypeField(s, t, fields[t]);
  return s;
}

void sampleTypeField(SampledVariables& s, std::size_t type, const SkeletonField& field) {
  const GridGeometry& g = field.distance.geometry();
  s.typeDistance[type] = field.distance.values();
  s.typeInside[type] = field.inside.values();
  std::vector<Vec3>& dirs = s.typeDirection[type];
  dirs.resize(field.direction.size());
  forEachRow(g.ny, [&](int j) {
    const std::size_t first = static_cast<std::size_t>(j) * g.nx;
    for (std::size_t k = first; k < first + static_cast<std::size_t>(g.nx); ++k) dirs[k] = planar(field.direction.values()[k]);
  });
}

SampledVariables sampleAt(const SampledVariables& grid, const GridGeometry& geometry, const std::vector<Vec2>& points) {
  SampledVariables s;
  s.count = points.size();
  std::vector<Stencil> st;
  st.reserve(points.size());
  for (const Vec2& p : points) st.push_back(stencilOf(geometry, p));
  auto each = [&](const auto& from, auto& to) {
    to.resize(points.size());
    for (std::size_t k = 0; k < points.size(); ++k) to[k] = blend(from, st[k]);
  };
  each(grid.position, s.position);
  each(grid.gradient, s.gradient);
  each(grid.current, s.current);
  each(grid.height, s.height);
  each(grid.depth, s.depth);
  each(grid.slope, s.slope);
  each(grid.speed, s.speed);
  s.x.resize(points.size());
  s.y.resize(points.size());
  s.normal.resize(points.size());
  s.temperature.resize(points.size());
  s.surfaceTemperature = grid.surfaceTemperature;
  s.temperatureLapse = grid.temperatureLapse;
  for (std::size_t k = 0; k < points.size(); ++k) {
    s.temperature[k] = s.surfaceTemperature - s.temperatureLapse * std::max(0.0, s.depth[k]);
    s.x[k] = points[k].x;
    s.y[k] = points[k].y;
    s.position[k].x = points[k].x;
    s.position[k].y = points[k].y;
    s.normal[k] = glm::normalize(Vec3(-s.gradient[k].x, -s.gradient[k].y, 1.0));
  }
  s.materials.resize(grid.materials.size());
  s.materialGradients.resize(grid.materials.size());
  for (std::size_t m = 0; m < grid.materials.size(); ++m) {
    each(grid.materials[m], s.materials[m]);
    each(grid.materialGradients[m], s.materialGradients[m]);
  }
  s.typeDistance.resize(grid.typeDistance.size());
  s.typeInside.resize(grid.typeDistance.size());
  s.typeDirection.resize(grid.typeDistance.size());
  for (std::size_t t = 0; t < grid.typeDistance.size(); ++t) {
    if (grid.typeDistance[t].empty()) {  // a field no expression reads: zeros, for ownTypeWithout to fill
      s.typeDistance[t].assign(points.size(), 0.0);
      s.typeInside[t].assign(points.size(), 0.0);
      s.typeDirection[t].assign(points.size(), Vec3(0.0));
      continue;
    }
    each(grid.typeDistance[t], s.typeDistance[t]);
    each(grid.typeInside[t], s.typeInside[t]);
    each(grid.typeDirection[t], s.typeDirection[t]);
    for (Vec3& d : s.typeDirection[t]) {
      const double l = glm::length(d);
      d = l > 0.0 ? d / l : Vec3(0.0);
    }
  }
  return s;
}

std::vector<SkeletonField> typeFields(const GridGeometry& geometry, const std::vector<char>& read,
                                      const std::vector<EnvironmentalObject>& objects) {
  std::vector<std::vector<const Skeleton*>> byType(read.size());
  for (const EnvironmentalObject& o : objects) byType[static_cast<std::size_t>(o.type)].push_back(&o.skeleton);
  std::vector<SkeletonField> fields(read.size());
  for (std::size_t t = 0; t < read.size(); ++t) {
    if (read[t]) fields[t] = skeletonField(geometry, byType[t]);
  }
  return fields;
}

Grid<double> finiteField(Grid<double> field) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : field.values()) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!std::isfinite(lo)) {
    std::fill(field.values().begin(), field.values().end(), 0.0);
    return field;
  }
  for (double& v : field.values()) {
    if (!std::isfinite(v)) v = v > 0.0 ? hi + 1.0 : lo - 1.0;
  }
  return field;
}

}  // namespace Atoll::ecosystem::detail
