#pragma once
/// @file Readers.h
/// @brief The parts of the ecosystem section's reader (io/scene/EcosystemSection.h), private to
/// it: the definitions (Definitions.cpp), the terrain (Terrain.cpp), the currents
/// (Currents.cpp) and the geomorphic events (Events.cpp), each read from and written back to
/// its JSON. Every error names the JSON path under "ecosystem".
#include <cstdint>
#include <string>
#include <vector>

#include "atoll/ecosystem/Events.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/scene/EcosystemSection.h"

namespace Atoll::io::ecosystem_section {

using json_fields::json;

/// The section's root path in error messages.
inline const std::string kRoot = "ecosystem";

// Field readers shared by the parts.
/// A finite number in [lo, hi].
double numberIn(const json& v, const std::string& path, double lo, double hi);
/// An integer in [lo, hi].
int integerIn(const json& v, const std::string& path, int lo, int hi);
/// A non-negative integer seed.
std::uint64_t seedAt(const json& v, const std::string& path);

// The definitions (Definitions.cpp).
/// "definitions": "default", an inline document or a file's path; `source` says which.
ecosystem::Definitions readDefinitionsAt(const json& v, std::string& source);

// The terrain (Terrain.cpp).
EcosystemTerrainSpec readTerrain(const json& t);
json terrainJson(const EcosystemTerrainSpec& t);

// The currents (Currents.cpp).
/// "currents": the simulation's settings into `settings`, the artist's strokes into `strokes`.
void readCurrents(const json& c, ecosystem::EcosystemSettings& settings, std::vector<CurrentStrokeSpec>& strokes);
json currentsJson(const ecosystem::EcosystemSettings& settings, const std::vector<CurrentStrokeSpec>& strokes);

// The geomorphic events (Events.cpp).
std::vector<ecosystem::GeomorphicEvent> readEvents(const json& events);
json eventsJson(const std::vector<ecosystem::GeomorphicEvent>& events);

// The coupling with erosion (Coupling.cpp).
/// "erosion": the rounds and what passes between the two engines; material names checked against
/// `definitions`.
ErosionCouplingSpec readErosionCoupling(const json& c, const ecosystem::Definitions& definitions);
json erosionCouplingJson(const ErosionCouplingSpec& c);

}  // namespace Atoll::io::ecosystem_section
