#include "atoll/ecosystem/Events.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

constexpr double kFootprintCut = 4.0;  // footprints reach 4σ from their centre

bool hasFootprint(EventKind k) { return k == EventKind::Subsidence || k == EventKind::Storm; }

// The samples (i0..i1, j0..j1) of `g` within `reach` [m] of `centre`; empty when i0 > i1 or j0 > j1.
struct Window {
  int i0, i1, j0, j1;
};

Window windowAround(const GridGeometry& g, Vec2 centre, double reach) {
  auto range = [](double lo, double hi, double origin, double cell, int n, int& a, int& b) {
    const double fa = std::ceil((lo - origin) / cell), fb = std::floor((hi - origin) / cell);
    a = static_cast<int>(std::clamp(fa, 0.0, double(n)));  // n: nothing
    b = static_cast<int>(std::clamp(fb, -1.0, double(n - 1)));
  };
  Window w{};
  range(centre.x - reach, centre.x + reach, g.origin.x, g.cellSize.x, g.nx, w.i0, w.i1);
  range(centre.y - reach, centre.y + reach, g.origin.y, g.cellSize.y, g.ny, w.j0, w.j1);
  return w;
}

// Calls f(i, j, G) for every sample of `g` within the footprint of `e`.
template <class F>
void forFootprint(const GridGeometry& g, const GeomorphicEvent& e, F&& f) {
  const Window w = windowAround(g, e.centre, kFootprintCut * e.sigma);
  for (int j = w.j0; j <= w.j1; ++j) {
    for (int i = w.i0; i <= w.i1; ++i) {
      const double G = footprint(Atoll::length(g.position(i, j) - e.centre), e.sigma);
      if (G > 0.0) f(i, j, G);
    }
  }
}

}  // namespace

double eventProgress(const GeomorphicEvent& e, double time) {
  if (time < e.start) return 0.0;
  if (time >= e.end) return 1.0;
  return std::clamp((time - e.start) / (e.end - e.start), 0.0, 1.0);
}

bool stormBlows(const GeomorphicEvent& e, double time) { return e.start <= time && time <= e.end; }

double footprint(double distance, double sigma) {
  if (!(distance <= kFootprintCut * sigma)) return 0.0;
  return std::exp(-(distance * distance) / (2.0 * sigma * sigma));
}

void validateEvent(const GeomorphicEvent& e) {
  if (e.kind != EventKind::WaterLevel && e.kind != EventKind::Subsidence && e.kind != EventKind::Storm &&
      e.kind != EventKind::Temperature)
    throw InputError("kind", "unknown event kind " + std::to_string(static_cast<int>(e.kind)));
  if (!std::isfinite(e.start)) throw InputError("start", "must be a finite time [s], got " + valueText(e.start));
  if (!std::isfinite(e.end)) throw InputError("end", "must be a finite time [s], got " + valueText(e.end));
  if (e.end < e.start)
    throw InputError("end", "must not come before the start (" + valueText(e.start) + " s), got " + valueText(e.end));
  if (e.kind != EventKind::Storm && !std::isfinite(e.amount))
    throw InputError("amount", "must be finite, got " + valueText(e.amount));
  if (hasFootprint(e.kind)) {
    if (!isFinite(e.centre)) throw InputError("centre", "must be a finite position [m]");
    if (!(std::isfinite(e.sigma) && e.sigma > 0.0))
      throw InputError("sigma", "must be a positive, finite length [m], got " + valueText(e.sigma));
  }
  if (e.kind == EventKind::Storm && !isFinite(e.wind)) throw InputError("wind", "must be a finite velocity [m/s]");
}

EventEffects applyEvents(const std::vector<GeomorphicEvent>& events, double time, double waterLevel, double temperature,
                         const Grid<float>& baseHeights, const Grid<Vec2>& userCurrents) {
  const GridGeometry& g = baseHeights.geometry();
  if (userCurrents.size() != 0 && (userCurrents.nx() != g.nx || userCurrents.ny() != g.ny))
    throw InputError("currents", "must have the heights' " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                                     " samples, got " + std::to_string(userCurrents.nx()) + " x " +
                                     std::to_string(userCurrents.ny()));
  for (std::size_t k = 0; k < events.size(); ++k) within("events[" + std::to_string(k) + "]", [&] { validateEvent(events[k]); });

  EventEffects out;
  out.waterLevel = waterLevel;
  out.temperature = temperature;
  out.userCurrents = userCurrents;
  Grid<double> rise;  // Σ G ΔH t_e [m], allocated at the first subsidence under way
  for (const GeomorphicEvent& e : events) {
    const double t = eventProgress(e, time);
    switch (e.kind) {
      case EventKind::WaterLevel:
        out.waterLevel += e.amount * t;
        break;
      case EventKind::Temperature:
        out.temperature += e.amount * t;
        break;
      case EventKind::Subsidence:
        if (t == 0.0 || e.amount == 0.0) break;
        if (rise.size() == 0) rise = Grid<double>(g, 0.0);
        forFootprint(g, e, [&](int i, int j, double G) { rise(i, j) += G * e.amount * t; });
        break;
      case EventKind::Storm:
        if (!stormBlows(e, time)) break;
        if (out.userCurrents.size() == 0) out.userCurrents = Grid<Vec2>(g, Vec2{});
        // G(0) = 1: the wind is v_wind at the epicentre.
        forFootprint(g, e, [&](int i, int j, double G) { out.userCurrents(i, j) += e.wind * G; });
        break;
    }
  }
  out.baseHeights = baseHeights;
  if (rise.size() != 0) {
    for (std::size_t k = 0; k < rise.size(); ++k) {
      if (rise.values()[k] != 0.0)
        out.baseHeights.values()[k] = static_cast<float>(double(baseHeights.values()[k]) + rise.values()[k]);
    }
  }
  return out;
}

}  // namespace Atoll::ecosystem
