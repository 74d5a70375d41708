#include "atoll/core/Limits.h"

#include <unistd.h>

#include <cmath>

#include "atoll/core/Error.h"

namespace Atoll::limits {

double physicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long pageSize = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || pageSize <= 0) return 8.0 * 1024 * 1024 * 1024;
  return double(pages) * double(pageSize);
}

void requireCoordinate(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got " + valueText(v));
  if (std::abs(v) > kWorldExtent)
    throw InputError(field, "must be within ±" + valueText(kWorldExtent) + " m (the world's extent), got " + valueText(v));
}

void requirePoint(Vec2 p, const std::string& field) {
  requireCoordinate(p.x, field + "[0]");
  requireCoordinate(p.y, field + "[1]");
}

void requirePoint(const Vec3& p, const std::string& field) {
  requireCoordinate(p.x, field + "[0]");
  requireCoordinate(p.y, field + "[1]");
  requireCoordinate(p.z, field + "[2]");
}

void requireLength(double v, const std::string& field, bool zeroAllowed) {
  if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got " + valueText(v));
  const bool low = zeroAllowed ? v < 0.0 : v <= 0.0;
  if (low || v > kMaxLength)
    throw InputError(field, std::string("must be ") + (zeroAllowed ? "in [0, " : "in (0, ") + valueText(kMaxLength) +
                                "] m, got " + valueText(v));
}

void requireRange(double v, double lo, double hi, const std::string& field) {
  if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got " + valueText(v));
  if (v < lo || v > hi) throw InputError(field, "must be in [" + valueText(lo) + ", " + valueText(hi) + "], got " + valueText(v));
}

void requireStrokeSize(std::size_t points, const std::string& field) {
  if (points > kMaxStrokePoints)
    throw InputError(field, "has " + std::to_string(points) + " points, at most " + std::to_string(kMaxStrokePoints));
}

void requireMemory(double bytes, const std::string& field, const std::string& what) {
  const double available = kMemoryShare * physicalMemoryBytes();
  if (bytes > available) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s would need about %.3g GB of memory; this machine allows %.3g GB for one run", what.c_str(),
                  bytes / 1e9, available / 1e9);
    throw InputError(field, buf);
  }
}

int clampedFloor(double x, int lo, int hi) {
  if (!(x >= lo)) return lo;  // also NaN
  if (x >= hi) return hi;
  return static_cast<int>(std::floor(x));
}

int clampedCeil(double x, int lo, int hi) {
  if (!(x > lo)) return lo;
  if (x >= hi) return hi;
  return static_cast<int>(std::ceil(x));
}

}  // namespace Atoll::limits
