/// @file Fields.cpp
/// @brief The field readers the erosion section's parts share.
#include "Readers.h"

#include "atoll/core/Limits.h"

namespace Atoll::io::erosion_section {

using namespace erosion;
using namespace flow;
using namespace json_fields;

// Height of the ground under (x, y): marches down the terrain's column.
double groundHeightAt(const GroundQuery& g, double x, double y) {
  const Box3 box = g.bounds();
  const auto hit = g.intersect(Vec3(x, y, box.max.z - 1e-6), Vec3(x, y, box.min.z + 1e-6));
  return hit ? hit->point.z : box.min.z;
}

// A position [m] within the world's extent.
double coordinateAt(const json& v, const std::string& path) {
  const double x = number(v, path);
  limits::requireCoordinate(x, path);
  return x;
}

// A length [m] in (0, kMaxLength], or [0, kMaxLength] when zero is allowed.
double lengthAt(const json& v, const std::string& path, bool zeroAllowed) {
  const double x = number(v, path);
  limits::requireLength(x, path, zeroAllowed);
  return x;
}

Vec3 positionAt(const json& v, const std::string& path) {
  const Vec3 x = vec3(v, path);
  limits::requirePoint(x, path);
  return x;
}

// The "points" of a stroke at `path`: [[x, y, z], …] [m] within the world's extent.
std::vector<Vec3> strokePoints(const json& o, const std::string& path) {
  if (!o.contains("points")) throw InputError(path + ".points", "is missing");
  std::vector<Vec3> points = vec3s(o["points"], path + ".points");
  for (std::size_t k = 0; k < points.size(); ++k) limits::requirePoint(points[k], path + ".points[" + std::to_string(k) + "]");
  return points;
}

AreaXY areaOf(const json& e, const std::string& path, const Box3& box) {
  AreaXY area{{box.min.x, box.min.y}, {box.max.x, box.max.y}};
  ifPresent(e, "area", [&](const json& v) {
    if (!v.is_array() || v.size() != 2) throw InputError(path + ".area", "must be [[x0, y0], [x1, y1]], got " + shown(v));
    area = {point(v[0], path + ".area[0]"), point(v[1], path + ".area[1]")};
    limits::requirePoint(area.min, path + ".area[0]");
    limits::requirePoint(area.max, path + ".area[1]");
  });
  return area;
}

}  // namespace Atoll::io::erosion_section
