#include "Readers.h"
#include "atoll/core/Error.h"

namespace Atoll::io::ecosystem_section {

using namespace json_fields;

namespace {

constexpr int kMaxRounds = 100;

std::string materialNames(const ecosystem::Definitions& d) {
  std::string names;
  for (const auto& m : d.materials) names += (names.empty() ? "" : ", ") + m.name;
  return names.empty() ? std::string("none") : names;
}

}  // namespace

ErosionCouplingSpec readErosionCoupling(const json& c, const ecosystem::Definitions& d) {
  const std::string p = kRoot + ".erosion";
  object(c, p);
  allowKeys(c, p, {"rounds", "hardness", "currents", "cover", "sediment"});
  ErosionCouplingSpec s;
  ifPresent(c, "rounds", [&](const json& v) { s.rounds = integerIn(v, p + ".rounds", 1, kMaxRounds); });
  ifPresent(c, "hardness", [&](const json& v) { s.hardness = boolean(v, p + ".hardness"); });
  ifPresent(c, "currents", [&](const json& v) { s.currents = boolean(v, p + ".currents"); });
  ifPresent(c, "cover", [&](const json& v) {
    s.cover = numberIn(v, p + ".cover", 0.0, 1e12);
    if (!(s.cover > 0.0)) throw InputError(p + ".cover", "must be a positive amount per square metre, got 0");
  });
  ifPresent(c, "sediment", [&](const json& v) {
    const std::string q = p + ".sediment";
    object(v, q);
    allowKeys(v, q, {"material", "rate"});
    if (!v.contains("material")) throw InputError(q + ".material", "is missing: the material the deposited sediment supplies");
    s.sedimentMaterial = text(v["material"], q + ".material");
    for (std::size_t m = 0; m < d.materials.size(); ++m) {
      if (d.materials[m].name == s.sedimentMaterial) s.sedimentIndex = static_cast<int>(m);
    }
    if (s.sedimentIndex < 0)
      throw InputError(q + ".material",
                       "'" + s.sedimentMaterial + "' is not a material of the definitions (known: " + materialNames(d) + ")");
    ifPresent(v, "rate", [&](const json& r) { s.sedimentRate = numberIn(r, q + ".rate", 0.0, 1e12); });
  });
  return s;
}

json erosionCouplingJson(const ErosionCouplingSpec& c) {
  json j = {{"rounds", c.rounds}, {"hardness", c.hardness}, {"currents", c.currents}, {"cover", c.cover}};
  if (!c.sedimentMaterial.empty()) j["sediment"] = {{"material", c.sedimentMaterial}, {"rate", c.sedimentRate}};
  return j;
}

}  // namespace Atoll::io::ecosystem_section
