#include "atoll/io/EcosystemFiles.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/io/Exr.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/Png.h"
#include "atoll/io/StagedFiles.h"

namespace Atoll::io {
namespace {

using ecosystem::SkeletonKind;
using json_fields::json;

std::uint8_t srgb(double linear) {
  return static_cast<std::uint8_t>(std::clamp(std::pow(std::clamp(linear, 0.0, 1.0), 1.0 / 2.2), 0.0, 1.0) * 255.0 + 0.5);
}

// Drawing on the preview, in pixels: x = grid column, y = image row (0 = north).
struct Canvas {
  int width, height;
  std::vector<std::uint8_t>& rgb;
  std::array<std::uint8_t, 3> colour;

  void disc(double cx, double cy, double r) {
    const int x0 = std::max(0, int(std::floor(cx - r))), x1 = std::min(width - 1, int(std::ceil(cx + r)));
    const int y0 = std::max(0, int(std::floor(cy - r))), y1 = std::min(height - 1, int(std::ceil(cy + r)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) > r * r) continue;
        std::uint8_t* px = &rgb[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3];
        px[0] = colour[0];
        px[1] = colour[1];
        px[2] = colour[2];
      }
    }
  }
  void line(double ax, double ay, double bx, double by) {
    const double l = std::hypot(bx - ax, by - ay);
    const int steps = std::max(1, int(std::ceil(2.0 * l)));
    for (int k = 0; k <= steps; ++k) {
      const double t = double(k) / steps;
      disc(ax + t * (bx - ax), ay + t * (by - ay), 0.75);
    }
  }
};

}  // namespace

std::string ecosystemObjectsJson(const EcosystemOutcome& o, int indent) {
  json objects = json::array();
  for (const ecosystem::EnvironmentalObject& obj : o.objects) {
    const ecosystem::ObjectTypeDefinition& t = o.definitions.types.at(static_cast<std::size_t>(obj.type));
    json pts = json::array();
    for (const Vec2& p : obj.skeleton.points) pts.push_back({p.x, p.y});
    objects.push_back({{"id", obj.id},
                       {"type", t.name},
                       {"skeleton", ecosystem::skeletonName(obj.skeleton.kind)},
                       {"points", pts},
                       {"age", obj.age},
                       {"fitness", std::isfinite(obj.fitness) ? json(obj.fitness) : json()},
                       {"iterations", obj.iterations},
                       {"forced", obj.forced}});
  }
  json reports = json::array();
  for (const ecosystem::IterationReport& r : o.reports)
    reports.push_back({{"spawned", r.spawned}, {"died", r.died}, {"alive", r.alive}});
  json passes = json::array();
  for (const ErosionPassOutcome& e : o.erosionPasses)
    passes.push_back({{"after_iteration", e.afterIteration}, {"detached", e.report.detached}, {"deposited", e.report.deposited}});
  const json doc = {{"schema", "atoll.ecosystem-objects"},
                    {"version", 1},
                    {"time", o.environment.time},
                    {"water_level", o.environment.waterLevel},
                    {"objects", objects},
                    {"iterations", reports},
                    {"erosion_passes", passes}};
  return doc.dump(indent);
}

std::vector<std::uint8_t> ecosystemPreview(const EcosystemOutcome& o) {
  const Grid<float>& h = o.environment.heights;
  const GridGeometry& g = h.geometry();
  const Grid<std::uint8_t> ground(g, 0);
  std::vector<std::uint8_t> rgb = shadedRelief(h, ground, {{{200, 190, 160}}}, o.environment.waterLevel);
  Canvas canvas{g.nx, g.ny, rgb, {}};
  auto column = [&](const Vec2& p) { return (p.x - g.origin.x) / g.cellSize.x; };
  auto row = [&](const Vec2& p) { return (g.ny - 1) - (p.y - g.origin.y) / g.cellSize.y; };
  for (const ecosystem::EnvironmentalObject& obj : o.objects) {
    const ecosystem::ObjectTypeDefinition& t = o.definitions.types.at(static_cast<std::size_t>(obj.type));
    canvas.colour = {srgb(t.color[0]), srgb(t.color[1]), srgb(t.color[2])};
    const std::vector<Vec2>& pts = obj.skeleton.points;
    if (obj.skeleton.kind == SkeletonKind::Point) {
      const double r = std::max(1.0, t.targetSize / std::min(g.cellSize.x, g.cellSize.y));
      canvas.disc(column(pts.front()), row(pts.front()), r);
      continue;
    }
    for (std::size_t k = 1; k < pts.size(); ++k) canvas.line(column(pts[k - 1]), row(pts[k - 1]), column(pts[k]), row(pts[k]));
    if (obj.skeleton.kind == SkeletonKind::Region && pts.size() > 2)
      canvas.line(column(pts.back()), row(pts.back()), column(pts.front()), row(pts.front()));
  }
  return rgb;
}

std::vector<std::string> writeEcosystemFiles(const EcosystemOutcome& o, const std::string& dir, const std::string& stem) {
  if (stem.empty() || stem.find('/') != std::string::npos)
    throw InputError("stem", "must be a plain file name, got '" + stem + "'");
  const ecosystem::Environment& env = o.environment;
  if (env.materials.size() != o.definitions.materials.size())
    throw InputError("ecosystem", "the outcome has " + std::to_string(env.materials.size()) + " material fields for " +
                                      std::to_string(o.definitions.materials.size()) + " materials");
  StagedFiles staged(dir);
  std::vector<std::string> paths;
  auto file = [&](const std::string& suffix) {
    paths.push_back(staged.target(stem + suffix));
    return staged.stage(stem + suffix);
  };
  writeTextFile(file(".objects.json"), ecosystemObjectsJson(o) + "\n");

  std::vector<Grid<float>> materials;
  for (const Grid<double>& m : env.materials) {
    Grid<float> f(m.geometry());
    for (std::size_t k = 0; k < m.size(); ++k) f.data()[k] = static_cast<float>(m.data()[k]);
    materials.push_back(std::move(f));
  }
  std::vector<ExrChannel> channels{{"height", &env.heights, nullptr}};
  for (std::size_t m = 0; m < materials.size(); ++m)
    channels.push_back({o.definitions.materials[m].name, &materials[m], nullptr});
  writeExr(file(".ecosystem.exr"), channels);

  const GridGeometry& g = env.heights.geometry();
  Grid<float> cx(g, 0.0f), cy(g, 0.0f);
  if (env.currents.size() == g.count()) {
    for (std::size_t k = 0; k < g.count(); ++k) {
      cx.data()[k] = static_cast<float>(env.currents.data()[k].x);
      cy.data()[k] = static_cast<float>(env.currents.data()[k].y);
    }
  }
  writeExr(file(".currents.exr"), {{"current_x", &cx, nullptr}, {"current_y", &cy, nullptr}});

  writePng(file(".ecosystem.png"), g.nx, g.ny, ecosystemPreview(o));
  writeTextFile(file(".ecosystem.json"), o.sceneJson + "\n");
  staged.commit();
  return paths;
}

}  // namespace Atoll::io
