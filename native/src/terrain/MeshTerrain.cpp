/// @file MeshTerrain.cpp
/// @brief Triangle meshes eroded by moving their vertices; Embree answers the ray queries.
#include "atoll/terrain/MeshTerrain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "EmbreeScene.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace Atoll::terrain {
namespace {

constexpr double kMaxStepPerEdge = 0.25;  // a vertex moves at most this share of its shortest edge per change
constexpr std::size_t kMaxBuckets = 1u << 21;
constexpr int kFoldRetries = 4;  // halvings of a change that would turn a triangle over

std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; }

Vec3 toVec(const float* p) { return Vec3(p[0], p[1], p[2]); }

// The mesh's sizes: x, y, z per vertex, three vertex indices per triangle, 32-bit indices.
void checkSizes(const TriangleMesh& m) {
  const std::vector<float>& pos = m.positions;
  if (pos.empty() || pos.size() % 3 != 0)
    throw InputError("mesh.positions", "needs x, y, z per vertex, got " + std::to_string(pos.size()) + " numbers");
  if (m.triangles.empty() || m.triangles.size() % 3 != 0)
    throw InputError("mesh.triangles", "needs 3 vertex indices per triangle, got " + std::to_string(m.triangles.size()));
  const std::size_t nv = pos.size() / 3, nt = m.triangles.size() / 3;
  if (nv >= std::numeric_limits<std::uint32_t>::max() || nt >= std::numeric_limits<std::uint32_t>::max())
    throw InputError("mesh", "too many vertices or triangles for 32-bit indices");
}

// The box around the vertices, every one of them finite.
Box3 finiteBounds(const std::vector<float>& pos) {
  Box3 box{Vec3(std::numeric_limits<double>::infinity()), Vec3(-std::numeric_limits<double>::infinity())};
  for (std::size_t v = 0; v < pos.size() / 3; ++v) {
    const Vec3 p = toVec(&pos[3 * v]);
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
      throw InputError("mesh.positions", "vertex " + std::to_string(v) + " is not finite");
    box.min = glm::min(box.min, p);
    box.max = glm::max(box.max, p);
  }
  return box;
}

// Every triangle names vertices of the mesh.
void checkIndices(const std::vector<std::uint32_t>& triangles, std::size_t nv) {
  for (std::size_t k = 0; k < triangles.size(); ++k)
    if (triangles[k] >= nv)
      throw InputError("mesh.triangles", "triangle " + std::to_string(k / 3) + " uses vertex " + std::to_string(triangles[k]) +
                                             " of " + std::to_string(nv));
}

// Orientation and manifoldness: a directed edge belongs to one triangle at most. Returns whether
// the mesh is closed (every directed edge has its opposite: no border).
bool checkEdges(const std::vector<std::uint32_t>& triangles) {
  const std::size_t nt = triangles.size() / 3;
  std::unordered_map<std::uint64_t, std::uint32_t> edges;
  edges.reserve(3 * nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t* tri = &triangles[3 * t];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = tri[e], b = tri[(e + 1) % 3];
      if (a == b) continue;  // a degenerate triangle: harmless
      if (!edges.emplace(edgeKey(a, b), static_cast<std::uint32_t>(t)).second)
        throw InputError("mesh.triangles", "edge (" + std::to_string(a) + ", " + std::to_string(b) +
                                               ") belongs to more than two triangles, or two triangles there "
                                               "disagree on which side is outside (recalculate the normals)");
    }
  }
  return std::all_of(edges.begin(), edges.end(), [&](const auto& e) {
    return edges.count(edgeKey(std::uint32_t(e.first & 0xFFFFFFFFu), std::uint32_t(e.first >> 32))) != 0;
  });
}

}  // namespace

MeshTerrain::MeshTerrain(TriangleMesh m) {
  checkSizes(m);
  const std::vector<float>& pos = m.positions;
  const std::size_t nv = pos.size() / 3, nt = m.triangles.size() / 3;
  const Box3 box = finiteBounds(pos);
  checkIndices(m.triangles, nv);
  closed_ = checkEdges(m.triangles);

  origin_ = 0.5 * (box.min + box.max);
  size_ = std::max(glm::length(box.max - box.min), 1e-9);
  positions_.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) positions_[v] = toVec(&pos[3 * v]) - origin_;
  triangles_ = std::move(m.triangles);
  zRef_ = box.min.z - origin_.z;
  checkOrientation();

  const double meanEdge = buildVertexTables();
  erosion_.assign(nv, 0.0f);
  deposition_.assign(nv, 0.0f);
  moved_.assign(nv, 0.0);
  placeBuckets(box, meanEdge);
  rebuildBuckets();

  std::vector<float> local(3 * nv);
  for (std::size_t v = 0; v < nv; ++v)
    for (int a = 0; a < 3; ++a) local[3 * v + a] = static_cast<float>(positions_[v][a]);
  scene_ = std::make_unique<detail::EmbreeScene>(local.data(), nv, triangles_.data(), nt, true);
}

// Ground on the right side: some area, a closed mesh enclosing a positive volume, an open one
// facing up on the whole.
void MeshTerrain::checkOrientation() const {
  double projected = 0.0, area = 0.0;
  for (std::size_t t = 0; t < triangles_.size() / 3; ++t) {
    const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]], c = positions_[triangles_[3 * t + 2]];
    const Vec3 n = glm::cross(b - a, c - a);
    projected += 0.5 * n.z;
    area += 0.5 * glm::length(n);
  }
  if (!(area > 1e-12 * size_ * size_)) throw InputError("mesh", "all triangles are degenerate (no area)");
  if (closed_ && !(matterVolume() > 0.0))
    throw InputError("mesh", "the closed mesh is inside out (its volume is " + valueText(matterVolume()) +
                                 " m^3): its normals must point outwards");
  if (!closed_ && !(projected > 0.0))
    throw InputError("mesh", "the open mesh faces down: its normals must point to the air (up)");
}

// Vertex -> triangles, and the largest step per vertex (a share of its shortest edge).
double MeshTerrain::buildVertexTables() {
  const std::size_t nv = positions_.size(), nt = triangles_.size() / 3;
  vertexTriangleStart_.assign(nv + 1, 0);
  for (std::uint32_t v : triangles_) ++vertexTriangleStart_[v + 1];
  for (std::size_t v = 0; v < nv; ++v) vertexTriangleStart_[v + 1] += vertexTriangleStart_[v];
  vertexTriangles_.resize(triangles_.size());
  std::vector<std::uint32_t> fill(vertexTriangleStart_.begin(), vertexTriangleStart_.end() - 1);
  std::vector<double> edgeSum(nv, 0.0), shortest(nv, std::numeric_limits<double>::infinity());
  std::vector<int> edgeCount(nv, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = triangles_[3 * t + e], b = triangles_[3 * t + (e + 1) % 3];
      vertexTriangles_[fill[a]++] = static_cast<std::uint32_t>(t);
      const double l = glm::length(positions_[a] - positions_[b]);
      for (std::uint32_t v : {a, b}) {
        edgeSum[v] += l;
        edgeCount[v] += 1;
        if (l > 0.0) shortest[v] = std::min(shortest[v], l);
      }
    }
  }
  maxStep_.resize(nv);
  double meanEdge = 0.0;
  for (std::size_t v = 0; v < nv; ++v) {
    maxStep_[v] = std::isfinite(shortest[v]) ? kMaxStepPerEdge * shortest[v] : 0.0;
    meanEdge += edgeCount[v] ? edgeSum[v] / edgeCount[v] : 0.0;
  }
  meanEdge /= double(nv);
  return meanEdge;
}

// The bounds (the box grown for emitters) and the bucket grid over the box of the vertices.
void MeshTerrain::placeBuckets(const Box3& box, double meanEdge) {
  const Vec3 extent = box.max - box.min;
  const double margin = 0.05 * size_;
  bounds_.min = box.min - Vec3(margin);
  bounds_.max = box.max + Vec3(margin, margin, margin + std::max(1.0, 0.5 * extent.z));

  // Buckets of about two edges, fewer if the mesh is huge.
  bucketSize_ = std::max(2.0 * meanEdge, 1e-6 * size_);
  for (;;) {
    bucketsX_ = std::max(1, static_cast<int>(std::ceil(extent.x / bucketSize_)) + 1);
    bucketsY_ = std::max(1, static_cast<int>(std::ceil(extent.y / bucketSize_)) + 1);
    bucketsZ_ = std::max(1, static_cast<int>(std::ceil(extent.z / bucketSize_)) + 1);
    if (double(bucketsX_) * bucketsY_ * bucketsZ_ <= double(kMaxBuckets)) break;
    bucketSize_ *= 1.5;
  }
  bucketOrigin_ = box.min - origin_;
}

MeshTerrain::~MeshTerrain() = default;

void MeshTerrain::rebuildBuckets() {
  const std::size_t nb = std::size_t(bucketsX_) * bucketsY_ * bucketsZ_, nv = positions_.size();
  std::vector<std::uint32_t> of(nv);
  bucketStart_.assign(nb + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3 f = (positions_[v] - bucketOrigin_) / bucketSize_;
    const int i = limits::clampedFloor(f.x, 0, bucketsX_ - 1);
    const int j = limits::clampedFloor(f.y, 0, bucketsY_ - 1);
    const int k = limits::clampedFloor(f.z, 0, bucketsZ_ - 1);
    of[v] = static_cast<std::uint32_t>((std::size_t(k) * bucketsY_ + j) * bucketsX_ + i);
    ++bucketStart_[of[v] + 1];
  }
  for (std::size_t b = 0; b < nb; ++b) bucketStart_[b + 1] += bucketStart_[b];
  bucketVertices_.resize(nv);
  std::vector<std::uint32_t> fill(bucketStart_.begin(), bucketStart_.end() - 1);
  for (std::size_t v = 0; v < nv; ++v) bucketVertices_[fill[of[v]]++] = static_cast<std::uint32_t>(v);
  std::fill(moved_.begin(), moved_.end(), 0.0);
  movedSinceRebuild_ = 0.0;
}

Vec3 MeshTerrain::triangleNormal(std::uint32_t t) const {
  const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]], c = positions_[triangles_[3 * t + 2]];
  const Vec3 n = glm::cross(b - a, c - a);
  const double l = glm::length(n);
  return l > 0.0 ? n / l : Vec3(0.0, 0.0, 1.0);
}

double MeshTerrain::triangleVolume(std::size_t t) const {
  const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]], c = positions_[triangles_[3 * t + 2]];
  const double projectedArea = 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
  return projectedArea * ((a.z + b.z + c.z) / 3.0 - zRef_);
}

bool MeshTerrain::inside(const Vec3& p) const {
  // Up, tilted a little so that the ray does not run along edges of axis-aligned meshes.
  static const Vec3 up = glm::normalize(Vec3(0.0123, 0.0371, 1.0));
  const Vec3 o = p - origin_;
  const float org[3] = {float(o.x), float(o.y), float(o.z)}, dir[3] = {float(up.x), float(up.y), float(up.z)};
  const auto hit = scene_->firstHit(org, dir, 0.0f, std::numeric_limits<float>::infinity());
  return hit && glm::dot(triangleNormal(hit->triangle), up) > 0.0;
}

std::optional<GroundHit> MeshTerrain::intersect(const Vec3& a, const Vec3& b) const {
  const Vec3 d = b - a, o = a - origin_;
  const double length = glm::length(d);
  if (!(length > 0.0)) return std::nullopt;
  const float org[3] = {float(o.x), float(o.y), float(o.z)}, dir[3] = {float(d.x), float(d.y), float(d.z)};
  const auto hit = scene_->firstHit(org, dir, 0.0f, 1.0f);
  if (!hit) return std::nullopt;
  const double t = std::min(1.0, double(hit->t) + 1e-6 * size_ / length);
  return GroundHit{a + d * t, triangleNormal(hit->triangle), t};
}

Vec3 MeshTerrain::normal(const Vec3& p) const {
  const Vec3 o = p - origin_;
  const float org[3] = {float(o.x), float(o.y), float(o.z)}, dir[3] = {0.0f, 0.0f, -1.0f};
  const auto hit = scene_->firstHit(org, dir, 0.0f, std::numeric_limits<float>::infinity());
  return hit ? triangleNormal(hit->triangle) : Vec3(0.0, 0.0, 1.0);
}

double MeshTerrain::matterNear(const Vec3& center, double radius, const Vec3& normal) const {
  // The ball under a flat surface, cut by the far side of the mesh: the thickness h behind the
  // contact (a ray inwards, against the normal) leaves pi (R^2 h' - h'^3 / 3), h' = min(h, R).
  const Vec3 o = center - origin_, n = glm::length(normal) > 0.0 ? glm::normalize(normal) : Vec3(0.0, 0.0, 1.0);
  const float org[3] = {float(o.x), float(o.y), float(o.z)}, dir[3] = {float(-n.x), float(-n.y), float(-n.z)};
  // Skip the contact's own triangle: start a little inside.
  const auto hit = scene_->firstHit(org, dir, static_cast<float>(1e-5 * size_), static_cast<float>(radius));
  const double h = hit ? std::min<double>(hit->t, radius) : radius;
  return std::numbers::pi * (radius * radius * h - h * h * h / 3.0);
}

namespace detail {

// A vertex a change moves: its weight w_v (eq. 5.11), the area A_v it shows along the change's
// direction, and the direction it moves along (its area vector until the direction is known).
struct FootprintVertex {
  std::uint32_t vertex;
  double weight, area;
  Vec3 normal;
};

}  // namespace detail

namespace {

// Every vertex of the footprint moves along one direction, the footprint's mean normal: each
// change is a height-field change in a local frame. (Moving each vertex along its own normal
// lets the roughness a change leaves steer the next one, and the surface crumples.)
// All of the footprint moves (a vertex left behind would become a spike); the volume counts
// the area each vertex shows along the direction (none for one that faces away).
// Returns sum(w_v A_v), 0 when the footprint has no mean normal.
double alongMeanNormal(std::vector<detail::FootprintVertex>& near) {
  Vec3 direction(0.0);
  for (const detail::FootprintVertex& m : near) direction += m.weight * m.normal;
  if (!(glm::length(direction) > 0.0)) return 0.0;
  direction = glm::normalize(direction);
  double sum = 0.0;
  for (detail::FootprintVertex& m : near) {
    m.area = std::max(0.0, glm::dot(m.normal, direction));
    m.normal = direction;
    sum += m.weight * m.area;
  }
  return sum;
}

}  // namespace

double MeshTerrain::applyChange(const Vec3& center, double radius, double volume) {
  validateChange(center, radius, volume);
  if (volume == 0.0) return 0.0;
  thread_local std::vector<detail::FootprintVertex> near;
  thread_local std::vector<std::uint32_t> touched;
  near.clear();
  touched.clear();
  gatherFootprint(center - origin_, radius, near, touched);
  const double sum = alongMeanNormal(near);
  if (!(sum > 0.0)) return 0.0;
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  thread_local std::vector<Vec3> before;
  thread_local std::vector<Vec3> start;
  before.clear();
  start.clear();
  double volumeBefore = 0.0;
  for (std::uint32_t t : touched) {
    volumeBefore += triangleVolume(t);
    const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]], e = positions_[triangles_[3 * t + 2]];
    before.push_back(glm::cross(b - a, e - a));
  }
  for (const detail::FootprintVertex& m : near) start.push_back(positions_[m.vertex]);
  if (!moveWithoutFolds(near, start, touched, before, scaleOfChange(near, volume, sum))) return 0.0;
  recordMoves(near, start);
  double after = 0.0;
  for (std::uint32_t t : touched) after += triangleVolume(t);
  dirty_ = true;
  return after - volumeBefore;
}

// The vertices within `radius` of c (relative to origin_), from the buckets, with their weights
// and area vectors; `touched` gets their triangles (repeated). None outside the bucket grid.
void MeshTerrain::gatherFootprint(const Vec3& c, double radius, std::vector<detail::FootprintVertex>& near,
                                  std::vector<std::uint32_t>& touched) const {
  const double reach = radius + movedSinceRebuild_;
  const Vec3 lo = (c - Vec3(reach) - bucketOrigin_) / bucketSize_, hi = (c + Vec3(reach) - bucketOrigin_) / bucketSize_;
  auto range = [](double v, int n) { return std::clamp(static_cast<int>(std::floor(std::clamp(v, -1.0, double(n)))), 0, n - 1); };
  if (hi.x < 0 || hi.y < 0 || hi.z < 0 || lo.x >= bucketsX_ || lo.y >= bucketsY_ || lo.z >= bucketsZ_) return;
  const int i0 = range(lo.x, bucketsX_), i1 = range(hi.x, bucketsX_), j0 = range(lo.y, bucketsY_), j1 = range(hi.y, bucketsY_),
            k0 = range(lo.z, bucketsZ_), k1 = range(hi.z, bucketsZ_);
  for (int k = k0; k <= k1; ++k)
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const std::size_t bucket = (std::size_t(k) * bucketsY_ + j) * bucketsX_ + i;
        for (std::uint32_t q = bucketStart_[bucket]; q < bucketStart_[bucket + 1]; ++q) {
          const std::uint32_t v = bucketVertices_[q];
          const double d = glm::length(positions_[v] - c);
          if (!(d < radius)) continue;
          Vec3 n(0.0);  // the sum of its triangles' area vectors
          for (std::uint32_t s = vertexTriangleStart_[v]; s < vertexTriangleStart_[v + 1]; ++s) {
            const std::uint32_t t = vertexTriangles_[s];
            const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]],
                       e = positions_[triangles_[3 * t + 2]];
            n += 0.5 * glm::cross(b - a, e - a);
            touched.push_back(t);
          }
          // (weight, the vertex's area vector; the direction and its projected area come next)
          near.push_back({v, std::sqrt(1.0 - (d / radius) * (d / radius)), 0.0, n / 3.0});  // eq. 5.11
        }
      }
}

// s of s w_v: Q / sum(w_v A_v), shrunk as a whole until no vertex moves more than its step
// (clamping vertices one by one would leave the short-edged ones behind as spikes).
double MeshTerrain::scaleOfChange(const std::vector<detail::FootprintVertex>& near, double volume, double sum) const {
  double s = volume / sum;
  for (const detail::FootprintVertex& m : near) {
    if (std::abs(s) * m.weight > maxStep_[m.vertex]) s = std::copysign(maxStep_[m.vertex] / m.weight, s);
  }
  return s;
}

// Moves the footprint by s w_v from `start`. No triangle may turn over in one change (a fold):
// the change is halved until none does; after kFoldRetries tries the footprint goes back to
// `start` and false is returned (nothing changes).
bool MeshTerrain::moveWithoutFolds(const std::vector<detail::FootprintVertex>& near, const std::vector<Vec3>& start,
                                   const std::vector<std::uint32_t>& touched, const std::vector<Vec3>& before, double s) {
  bool folded = true;
  for (int attempt = 0; attempt < kFoldRetries && folded; ++attempt, s *= 0.5) {
    for (std::size_t q = 0; q < near.size(); ++q) positions_[near[q].vertex] = start[q] + near[q].normal * (s * near[q].weight);
    folded = false;
    for (std::size_t q = 0; q < touched.size() && !folded; ++q) {
      const std::uint32_t t = touched[q];
      const Vec3 a = positions_[triangles_[3 * t]], b = positions_[triangles_[3 * t + 1]], e = positions_[triangles_[3 * t + 2]];
      folded = !(glm::dot(glm::cross(b - a, e - a), before[q]) > 0.0);
    }
  }
  if (folded) {  // give up: nothing changes
    for (std::size_t q = 0; q < near.size(); ++q) positions_[near[q].vertex] = start[q];
    return false;
  }
  return true;
}

// Erosion (inwards) and deposition (outwards) per vertex, and how far the vertices moved since
// the buckets were built.
void MeshTerrain::recordMoves(const std::vector<detail::FootprintVertex>& near, const std::vector<Vec3>& start) {
  for (std::size_t q = 0; q < near.size(); ++q) {
    const detail::FootprintVertex& m = near[q];
    const double step = glm::dot(positions_[m.vertex] - start[q], m.normal);
    if (step < 0.0) {
      erosion_[m.vertex] += static_cast<float>(-step);
    } else {
      deposition_[m.vertex] += static_cast<float>(step);
    }
    moved_[m.vertex] += std::abs(step);
    movedSinceRebuild_ = std::max(movedSinceRebuild_, moved_[m.vertex]);
  }
}

void MeshTerrain::changesApplied() {
  if (!dirty_) return;
  float* buffer = scene_->vertices();
  for (std::size_t v = 0; v < positions_.size(); ++v)
    for (int a = 0; a < 3; ++a) buffer[3 * v + a] = static_cast<float>(positions_[v][a]);
  scene_->refit();
  rebuildBuckets();
  dirty_ = false;
}

double MeshTerrain::matterVolume() const {
  double sum = 0.0;
  for (std::size_t t = 0; t < triangles_.size() / 3; ++t) sum += triangleVolume(t);
  return sum;
}

TriangleMesh MeshTerrain::mesh() const {
  TriangleMesh m;
  m.positions.resize(3 * positions_.size());
  for (std::size_t v = 0; v < positions_.size(); ++v) {
    const Vec3 p = vertex(v);
    for (int a = 0; a < 3; ++a) m.positions[3 * v + a] = static_cast<float>(p[a]);
  }
  m.triangles = triangles_;
  return m;
}

TerrainState MeshTerrain::state(const Grid3Geometry&) const {
  TerrainState s;
  s.mesh = mesh();
  s.vertexErosion = vertexErosion();
  s.vertexDeposition = vertexDeposition();
  return s;
}

}  // namespace Atoll::terrain
