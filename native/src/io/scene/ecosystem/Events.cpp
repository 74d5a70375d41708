#include <algorithm>
#include <cmath>

#include "Readers.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::io::ecosystem_section {

using namespace json_fields;
using ecosystem::EventKind;
using ecosystem::GeomorphicEvent;

namespace {

constexpr double kMaxTime = 1e15;          // event times [s] (some 30 million years)
constexpr double kMaxSpeed = 1e5;          // storm winds [m/s]
constexpr double kMaxTemperature = 100.0;  // temperature changes [°C]

const char* kindName(EventKind k) {
  switch (k) {
    case EventKind::WaterLevel:
      return "water_level";
    case EventKind::Subsidence:
      return "subsidence";
    case EventKind::Storm:
      return "storm";
    case EventKind::Temperature:
      return "temperature";
  }
  return "water_level";
}

GeomorphicEvent readEvent(const json& e, const std::string& p) {
  object(e, p);
  if (!e.contains("kind")) throw InputError(p + ".kind", "is missing: one of water_level, subsidence, storm, temperature");
  const std::string kind = text(e["kind"], p + ".kind");
  GeomorphicEvent ev;
  if (kind == "water_level") {
    ev.kind = EventKind::WaterLevel;
    allowKeys(e, p, {"kind", "start", "end", "amount"});
  } else if (kind == "subsidence") {
    ev.kind = EventKind::Subsidence;
    allowKeys(e, p, {"kind", "start", "end", "amount", "centre", "sigma"});
  } else if (kind == "storm") {
    ev.kind = EventKind::Storm;
    allowKeys(e, p, {"kind", "start", "end", "centre", "sigma", "wind"});
  } else if (kind == "temperature") {
    ev.kind = EventKind::Temperature;
    allowKeys(e, p, {"kind", "start", "end", "amount"});
  } else {
    throw InputError(p + ".kind", "'" + kind + "' is not one of water_level, subsidence, storm, temperature");
  }
  ifPresent(e, "start", [&](const json& v) { ev.start = numberIn(v, p + ".start", 0.0, kMaxTime); });
  ev.end = ev.start;
  ifPresent(e, "end", [&](const json& v) { ev.end = numberIn(v, p + ".end", 0.0, kMaxTime); });
  if (ev.end < ev.start)
    throw InputError(p + ".end", "must not come before the start (" + valueText(ev.start) + " s), got " + valueText(ev.end));
  ifPresent(e, "amount", [&](const json& v) {
    ev.amount = ev.kind == EventKind::Temperature ? numberIn(v, p + ".amount", -kMaxTemperature, kMaxTemperature)
                                                  : numberIn(v, p + ".amount", -limits::kMaxLength, limits::kMaxLength);
  });
  ifPresent(e, "centre", [&](const json& v) {
    ev.centre = point(v, p + ".centre");
    limits::requirePoint(ev.centre, p + ".centre");
  });
  ifPresent(e, "wind", [&](const json& v) {
    ev.wind = point(v, p + ".wind");
    if (std::max(std::abs(ev.wind.x), std::abs(ev.wind.y)) > kMaxSpeed)
      throw InputError(p + ".wind", "must be within " + valueText(kMaxSpeed) + " m/s per component");
  });
  if (ev.kind == EventKind::Subsidence || ev.kind == EventKind::Storm) {
    if (!e.contains("sigma") || e["sigma"].is_null())
      throw InputError(p + ".sigma", std::string("is missing: a ") + kind + " needs the width of its footprint [m]");
    ev.sigma = number(e["sigma"], p + ".sigma");
    limits::requireLength(ev.sigma, p + ".sigma");
  }
  return ev;
}

}  // namespace

std::vector<GeomorphicEvent> readEvents(const json& events) {
  const std::string p = kRoot + ".events";
  if (!events.is_array()) throw InputError(p, "must be a list of events, got " + shown(events));
  if (events.size() > kMaxEcosystemEvents)
    throw InputError(p, "has " + std::to_string(events.size()) + " events, more than " + std::to_string(kMaxEcosystemEvents));
  std::vector<GeomorphicEvent> out;
  for (std::size_t k = 0; k < events.size(); ++k) out.push_back(readEvent(events[k], p + "[" + std::to_string(k) + "]"));
  return out;
}

json eventsJson(const std::vector<GeomorphicEvent>& events) {
  json list = json::array();
  for (const GeomorphicEvent& e : events) {
    json j = {{"kind", kindName(e.kind)}, {"start", e.start}, {"end", e.end}};
    if (e.kind != EventKind::Storm) j["amount"] = e.amount;
    if (e.kind == EventKind::Subsidence || e.kind == EventKind::Storm) {
      j["centre"] = {e.centre.x, e.centre.y};
      j["sigma"] = e.sigma;
    }
    if (e.kind == EventKind::Storm) j["wind"] = {e.wind.x, e.wind.y};
    list.push_back(j);
  }
  return list;
}

}  // namespace Atoll::io::ecosystem_section
