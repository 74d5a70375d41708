#include "atoll/island/IslandGenerator.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <new>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/PiecewiseLinear.h"
#include "atoll/island/CoralReef.h"
#include "atoll/island/RadialLayout.h"
#include "atoll/island/WindField.h"

namespace Atoll::island {
namespace {

// Memory of one sample through a whole run: the four fields, the wind raster, the files'
// buffers (EXR channels, PNG, the PLY's vertices and quads) [bytes].
constexpr double kIslandBytesPerSample = 96.0;
constexpr int kWarpIterations = 6;  // fixed-point steps of the inverse warp, at most

void requireFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got " + valueText(v));
}

// The profile as z(r): r measured from its first point, outwards in the drawing's direction.
// Tiny backward wobbles of a hand-drawn stroke (< 0.5% of its extent) are dropped.
PiecewiseLinear radialProfile(const std::vector<Vec2>& profile) {
  const std::string field = "island.profile.points";
  if (profile.size() < 2) throw InputError(field, "needs at least 2 points, it has " + std::to_string(profile.size()));
  for (std::size_t i = 0; i < profile.size(); ++i)
    if (!isFinite(profile[i])) throw InputError(field + "[" + std::to_string(i) + "]", "is not a finite point");
  const double s0 = profile.front().x;
  const double direction = profile.back().x >= s0 ? 1.0 : -1.0;
  const double extent = std::abs(profile.back().x - s0);
  if (!(extent > 0.0)) throw InputError(field, "has no horizontal extent: draw it from the centre outwards");
  std::vector<double> rs{0.0}, zs{profile.front().y};
  for (std::size_t i = 1; i < profile.size(); ++i) {
    const double r = direction * (profile[i].x - s0);
    if (r <= rs.back()) {
      if (rs.back() - r > 0.005 * extent)
        throw InputError(field + "[" + std::to_string(i) + "]", "goes backwards at point " + std::to_string(i) + " (from " +
                                                                    valueText(rs.back()) + " m to " + valueText(r) +
                                                                    " m from the centre); draw it outwards only");
      continue;
    }
    rs.push_back(r);
    zs.push_back(profile[i].y);
  }
  return PiecewiseLinear(std::move(rs), std::move(zs));
}

// h_profile over x~: the profile's r axis mapped with the mean ring radii, with knots at every
// integer x~ so that it is exactly the drawn profile along a circle of mean radii (eq. 2.1-2.2).
PiecewiseLinear profileOverXtilde(const PiecewiseLinear& zOfR, const RadialLayout& layout) {
  double radii[kRingCount];
  for (int k = 0; k < kRingCount; ++k) radii[k] = layout.meanRadius(k);
  std::vector<double> rs = zOfR.xs();
  rs.insert(rs.end(), radii, radii + kRingCount);
  std::sort(rs.begin(), rs.end());
  rs.erase(std::unique(rs.begin(), rs.end()), rs.end());
  std::vector<double> xt, z;
  for (double r : rs) {
    const double x = piecewiseDistance(r, radii, kRingCount);
    if (!xt.empty() && x <= xt.back()) continue;
    xt.push_back(x);
    z.push_back(zOfR(r));
  }
  return PiecewiseLinear(std::move(xt), std::move(z));
}

// rho(x~): the per-band resistances at the middle of each band.
PiecewiseLinear resistanceOverXtilde(const std::array<double, 6>& rho) {
  return PiecewiseLinear({0.5, 1.5, 2.5, 3.5, 4.5, 5.5}, {rho.begin(), rho.end()});
}

Region regionAt(double xt, double crestStart) {
  if (xt < 1.0) return Region::Island;
  if (xt < 2.0) return Region::Beach;
  if (xt < 3.0) return Region::Lagoon;
  if (xt < 4.0) return xt - 3.0 < crestStart ? Region::BackReef : Region::ReefCrest;
  if (xt < 5.0) return Region::ForeReef;
  return Region::Abyss;
}

Vec2 islandCenter(const IslandSketch& s) {
  if (s.center) return *s.center;
  std::vector<Vec2> ring;
  for (const Vec2& p : s.rings[0].points)
    if (isFinite(p)) ring.push_back(p);
  if (ring.size() < 3) throw InputError("island.rings[0].points", "ring 'island' needs at least 3 points");
  return RadialLayout::centroid(ring);
}

// The rings around the centre; a centre the artist gave that the rings do not surround is named
// as the field to fix.
RadialLayout layoutOf(const IslandSketch& s) {
  try {
    return RadialLayout::fromRings(s.rings, islandCenter(s));
  } catch (const InputError& e) {
    if (s.center && e.detail().find("the island centre") != std::string::npos) throw InputError("island.center", e.what());
    throw;
  }
}

GridGeometry gridFor(const IslandSketch& s, const RadialLayout& layout) {
  const GridSpec& g = s.grid;
  const double fit = 2.3 * layout.maxRadius(kRingCount - 1);
  const Vec2 size = g.size.value_or(Vec2{fit, fit});
  const Vec2 c = g.center.value_or(layout.center());
  GridGeometry geo;
  geo.nx = g.nx;
  geo.ny = g.ny;
  geo.cellSize = {size.x / g.nx, size.y / g.ny};
  geo.origin = c - size * 0.5 + geo.cellSize * 0.5;
  // Derived from the rings when no size is given: checked like a given one.
  if (!g.size) {
    limits::requireLength(size.x, "island.grid.size (derived from the abyss ring)");
    limits::requireLength(size.y, "island.grid.size (derived from the abyss ring)");
  }
  if (!(geo.cellSize.x >= 1e-6 && geo.cellSize.y >= 1e-6))
    throw InputError(g.size ? "island.grid.size" : "island.rings",
                     "gives cells of " + valueText(std::min(geo.cellSize.x, geo.cellSize.y)) + " m; at least 1e-06 m");
  return geo;
}

}  // namespace

void validateSketch(const IslandSketch& s) {
  using namespace limits;
  const GridSpec& g = s.grid;
  if (g.nx < 2 || g.ny < 2 || g.nx > kMaxGridSide || g.ny > kMaxGridSide)
    throw InputError("island.grid.resolution", "each side must be in [2, " + std::to_string(kMaxGridSide) + "], got [" +
                                                   std::to_string(g.nx) + ", " + std::to_string(g.ny) + "]");
  const double samples = double(g.nx) * double(g.ny);
  if (samples > kMaxGridSamples)
    throw InputError("island.grid.resolution",
                     "too many samples (" + valueText(samples) + "), at most " + valueText(kMaxGridSamples));
  requireMemory(samples * kIslandBytesPerSample, "island.grid.resolution",
                "an island of " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " samples");
  if (g.size) {
    requireLength(g.size->x, "island.grid.size[0]");
    requireLength(g.size->y, "island.grid.size[1]");
  }
  if (g.center) requirePoint(*g.center, "island.grid.center");
  if (s.center) requirePoint(*s.center, "island.center");
  requireCoordinate(s.waterLevel, "island.water_level");
  for (std::size_t k = 0; k < s.rings.size(); ++k) {
    const std::string field = "island.rings[" + std::to_string(k) + "].points";
    requireStrokeSize(s.rings[k].points.size(), field);
    for (std::size_t i = 0; i < s.rings[k].points.size(); ++i)
      requirePoint(s.rings[k].points[i], field + "[" + std::to_string(i) + "]");
  }
  requireStrokeSize(s.profile.size(), "island.profile.points");
  for (std::size_t i = 0; i < s.profile.size(); ++i)
    requirePoint(s.profile[i], "island.profile.points[" + std::to_string(i) + "]");
  requireRange(s.subsidence, 0.0, 1.0, "island.subsidence");
  for (std::size_t b = 0; b < s.resistance.size(); ++b)
    requireRange(s.resistance[b], 0.0, 1.0, "island.resistance." + std::string(kResistanceBands[b]));
  const CoralParams& c = s.coral;
  requireRange(c.photicDepth, 0.0, 1e4, "island.coral.photic_depth");
  // The reef's depths lie within the photic zone, where corals grow: the message names both
  // fields, since either may be the one that was changed.
  for (const auto& [depth, field] : {std::pair{c.crestDepth, "island.coral.crest_depth"},
                                     {c.backReefDepth, "island.coral.back_reef_depth"},
                                     {c.lagoonDepth, "island.coral.lagoon_depth"}}) {
    requireFinite(depth, field);
    if (depth < 0.0 || depth > c.photicDepth)
      throw InputError(field, "must be in [0, " + valueText(c.photicDepth) + "], the island.coral.photic_depth (corals grow " +
                                  "only in the photic zone), got " + valueText(depth));
  }
  requireRange(c.crestStart, 0.0, 1.0, "island.coral.crest_start");
  if (c.crestStart <= 0.0 || c.crestStart >= 1.0)
    throw InputError("island.coral.crest_start", "must be strictly between 0 and 1, got " + valueText(c.crestStart));
  requireFinite(c.smoothness, "island.coral.smoothness");
  if (c.smoothness <= 0.0 || c.smoothness > 1e6)
    throw InputError("island.coral.smoothness", "must be in (0, 1e6] 1/m, got " + valueText(c.smoothness));
  for (std::size_t w = 0; w < s.wind.size(); ++w) {
    const std::string field = "island.wind[" + std::to_string(w) + "]";
    const WindStroke& ws = s.wind[w];
    requireLength(ws.width, field + ".width");
    requireRange(ws.strength, -kMaxLength, kMaxLength, field + ".strength");
    requireStrokeSize(ws.points.size(), field + ".points");
    double along = 0.0;
    for (std::size_t i = 0; i < ws.points.size(); ++i) {
      requirePoint(ws.points[i], field + ".points[" + std::to_string(i) + "]");
      if (i > 0) along += length(ws.points[i] - ws.points[i - 1]);
    }
    std::size_t distinct = ws.points.empty() ? 0 : 1;
    for (std::size_t i = 1; i < ws.points.size(); ++i)
      if (length2(ws.points[i] - ws.points[i - 1]) > 1e-18) ++distinct;
    if (distinct < 2) throw InputError(field + ".points", "a wind stroke needs at least 2 distinct points");
    // The stroke is resampled every quarter width along its length.
    if (along / (0.25 * ws.width) > kMaxCurveSamples)
      throw InputError(field + ".width", valueText(ws.width) + " m samples the " + valueText(along) + " m stroke " +
                                             valueText(along / (0.25 * ws.width)) + " times, at most " +
                                             valueText(kMaxCurveSamples) + " (use a width of at least " +
                                             valueText(4.0 * along / kMaxCurveSamples) + " m)");
  }
  radialProfile(s.profile);
}

GridGeometry islandGrid(const IslandSketch& sketch) {
  validateSketch(sketch);
  return gridFor(sketch, layoutOf(sketch));
}

namespace {
IslandFields generateValidated(const IslandSketch& sketch, JobControl* job);
}  // namespace

IslandFields generateIsland(const IslandSketch& sketch, JobControl* job) {
  try {
    return generateValidated(sketch, job);
  } catch (const std::bad_alloc&) {  // despite the estimate (validateSketch): the same kind of error
    throw InputError("island.grid.resolution", "ran out of memory generating " + std::to_string(sketch.grid.nx) + " x " +
                                                   std::to_string(sketch.grid.ny) + " samples; use a smaller grid");
  }
}

namespace {
IslandFields generateValidated(const IslandSketch& sketch, JobControl* job) {
  validateSketch(sketch);
  const RadialLayout layout = layoutOf(sketch);
  const PiecewiseLinear hProfile = profileOverXtilde(radialProfile(sketch.profile), layout);
  const PiecewiseLinear rho = resistanceOverXtilde(sketch.resistance);
  const CoralReef reef(sketch.coral, sketch.waterLevel);
  const GridGeometry geo = gridFor(sketch, layout);
  reportProgress(job, 0.05);
  WindField wind(sketch.wind, geo);
  wind.scale([&](Vec2 q) { return 1.0 - rho(layout.xtilde(q)); });  // Phi~ of eq. 2.5
  reportProgress(job, 0.2);

  IslandFields out;
  out.height = Grid<float>(geo);
  out.regions = Grid<std::uint8_t>(geo);
  out.coral = Grid<float>(geo);
  out.xtilde = Grid<float>(geo);
  out.waterLevel = sketch.waterLevel;
  out.center = layout.center();

  const double lambda = sketch.subsidence;
  const double L = sketch.waterLevel;
  const double crestStart = sketch.coral.crestStart;
  // The inverse warp stops once a step moves the source point less than 1/1000 of a cell.
  const double tolerance2 = 1e-6 * length2(geo.cellSize);
  std::atomic<bool> stop{false};
  tbb::parallel_for(tbb::blocked_range<int>(0, geo.ny, 16), [&](const tbb::blocked_range<int>& rows) {
    if (stop.load(std::memory_order_relaxed)) return;
    if (job && job->cancelled()) {
      stop = true;
      return;
    }
    for (int j = rows.begin(); j != rows.end(); ++j) {
      for (int i = 0; i < geo.nx; ++i) {
        const Vec2 p = geo.position(i, j);
        // Inverse warp (eq. 2.4): find q with q + Phi~(q) = p by fixed-point steps.
        Vec2 q = p;
        if (!wind.empty()) {
          for (int it = 0; it < kWarpIterations; ++it) {
            const Vec2 next = p - wind.displacement(q);
            const bool converged = length2(next - q) < tolerance2;
            q = next;
            if (converged) break;  // also where the wind does not reach: Phi~ = 0, q = p
          }
        }
        const double xt = layout.xtilde(q);
        const double h0 = hProfile(xt);
        const double a = subside(h0, lambda, L);
        const double h = reef.blend(a, xt);
        out.height(i, j) = static_cast<float>(h);
        out.coral(i, j) = static_cast<float>(std::max(0.0, h - a));
        out.xtilde(i, j) = static_cast<float>(xt);
        out.regions(i, j) = static_cast<std::uint8_t>(regionAt(xt, crestStart));
      }
    }
  });
  if (stop.load() || (job && job->cancelled())) throw Cancelled();
  reportProgress(job, 1.0);
  return out;
}

}  // namespace

}  // namespace Atoll::island
