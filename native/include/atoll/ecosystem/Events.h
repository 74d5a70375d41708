#pragma once
/// @file Events.h
/// @brief Geomorphic events (thesis §3.6.2): changes of the environment with a start and an end
/// in simulated time, whose progress t_e in [0, 1] the ecosystem applies at every iteration:
/// water-level changes, subsidence and uplift with a Gaussian footprint, storms, temperature
/// changes. Objects feel them through their fitness (depth, currents, temperature...).
///
/// With G(x) = exp(-x² / 2σ²) the footprint of an event centred on q, at time t:
///   L(t)      = L0 + Σ ΔL_e t_e                      (water level, linear during the event)
///   H0(p, t)  = H0(p) + Σ G(|p − q|) ΔH_e t_e         (subsidence ΔH < 0, uplift ΔH > 0)
///   W_user(p) = W*_user(p) + Σ v_wind G(|p − q|) / G(0)   (storms blowing at t)
///   T0(t)     = T0 + Σ ΔT_e t_e                      (the water's surface temperature)
/// and the water at p is T(p) = T0(t) − c · max(0, depth(p)) (c: the ecosystem's
/// temperatureLapse).
///
/// Where this departs from the thesis:
///  - subsidence: the thesis writes H = H0 · Σ G ΔH t_e, a product that would flatten the terrain
///    to 0 when no event is under way; the change is added instead, so ΔH is in metres;
///  - storms: as in the thesis, t_e is left out: a storm blows at full force from its start to
///    its end and stops at once (its currents are gone after the end);
///  - temperature: the thesis' formula is lost from its text, which names only ΔT_e, T0 and "c a
///    very small factor"; the formula above is the one used here;
///  - footprints are cut at 4σ (G(4σ) = 3.4e-4): the samples further from q are left exactly as
///    they were.
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"

namespace Atoll::ecosystem {

/// @brief What an event changes.
enum class EventKind {
  WaterLevel,   ///< L = L0 + sum ΔL_e t_e (linear during the event)
  Subsidence,   ///< H0(p) += G(|p - q|) ΔH_e t_e: ΔH < 0 subsidence, > 0 uplift
  Storm,        ///< W_user(p) += v_wind G(|p - q|) / G(0), at full force from start to end (no t_e)
  Temperature,  ///< the water's surface temperature T0 + sum ΔT_e t_e
};

/// @brief One event. Times are simulated seconds (the ecosystem's `time`); start == end is a
/// sudden change (t_e jumps from 0 to 1 at start).
struct GeomorphicEvent {
  EventKind kind = EventKind::WaterLevel;
  double start = 0.0;   ///< [s]
  double end = 0.0;     ///< [s], >= start
  double amount = 0.0;  ///< WaterLevel: ΔL [m]; Subsidence: ΔH [m]; Temperature: ΔT [°C]; Storm: unused
  Vec2 centre;          ///< Subsidence, Storm: the epicentre q [m]
  double sigma = 0.0;   ///< Subsidence, Storm: the footprint's standard deviation [m], > 0
  Vec2 wind;            ///< Storm: v_wind at the epicentre [m/s]
};

/// @brief Progress t_e of `e` at `time`: 0 before start, 1 from end on, linear between (a sudden
/// event: 0 before start, 1 from start on).
double eventProgress(const GeomorphicEvent& e, double time);

/// @brief Whether a storm `e` blows at `time` (start <= time <= end).
bool stormBlows(const GeomorphicEvent& e, double time);

/// @brief The footprint G(d) = exp(-d² / 2σ²) of an event at distance d [m] from its centre, 0
/// beyond 4σ (where the events stop changing samples).
double footprint(double distance, double sigma);

/// @brief Checks an event's values. @throws InputError naming "kind", "start", "end", "amount",
/// "centre", "sigma" or "wind" (not finite, end < start, sigma <= 0 where used).
void validateEvent(const GeomorphicEvent& e);

/// @brief The environment the events make at `time` from the one given.
struct EventEffects {
  double waterLevel = 0.0;   ///< L [m]
  double temperature = 0.0;  ///< surface temperature [°C]
  Grid<float> baseHeights;   ///< H0 with every subsidence and uplift [m]
  Grid<Vec2> userCurrents;   ///< W_user with every storm blowing [m/s] (empty when both are none)
};

/// @brief Applies `events` at `time` to the initial water level, surface temperature, heights and
/// user currents (which may be empty). Only the samples within 4 sigma of a footprint change.
/// The events add up in their order; heights are summed in double and stored as float once.
/// @throws InputError naming "events[k].<field>" for a bad event, "currents" for user currents
/// not on the heights' samples.
EventEffects applyEvents(const std::vector<GeomorphicEvent>& events, double time, double waterLevel, double temperature,
                         const Grid<float>& baseHeights, const Grid<Vec2>& userCurrents);

}  // namespace Atoll::ecosystem
