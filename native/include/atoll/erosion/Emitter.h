#pragma once
/// @file Emitter.h
/// @brief Where particles start: rain over an area, a source point, towards the coast, close to
/// the surface, along a stroke. Emitters are pure functions of (seed, iteration, index).
#include <cstdint>

#include "atoll/core/GroundQuery.h"
#include "atoll/core/Vec3.h"

namespace Atoll::erosion {

/// @brief Start state of one particle.
struct Emission {
  Vec3 position;       ///< [m], outside the ground; NaN when the emitter found no valid position: skip it
  Vec3 velocity{0.0};  ///< initial velocity v_0 [m/s]
};

/// @brief Produces the start of particle `index` of `iteration`. Must be deterministic in its
/// arguments and safe to call from many threads (draw with RandomStream(seed, iteration, index)).
class Emitter {
 public:
  virtual ~Emitter() = default;
  virtual Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const = 0;
};

}  // namespace Atoll::erosion
