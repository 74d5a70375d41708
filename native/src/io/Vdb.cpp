/// @file Vdb.cpp
/// @brief Height fields as OpenVDB fog volumes, dense voxel grids as sparse float and vector
/// grids and back. The only translation unit that includes OpenVDB.
#include "atoll/io/Vdb.h"

#include <cstdio>

// OpenVDB's templates keep per-type statics (e.g. Tree::sTreeTypeName, set through a
// std::call_once lambda). Under the project's -fvisibility=hidden our instantiations would be
// hidden while libstdc++'s call_once helpers for the same lambda stay exported, so the
// library's initialize() could run our lambda and then read its own, never-set static
// (segfault in openvdb::initialize). Default visibility keeps each static a single object; in
// the Python module the version script still localises everything but PyInit__atoll.
#pragma GCC visibility push(default)
#include <openvdb/io/Archive.h>
#include <openvdb/io/File.h>
#include <openvdb/io/io.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/Prune.h>
#pragma GCC visibility pop
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "WriteBytes.h"
#include "atoll/core/Error.h"

namespace Atoll::io {
namespace {

/// openvdb::initialize() on first use, never from a global constructor.
void ensureOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

constexpr int kLeafDim = 8;                      // openvdb::FloatTree leaf edge [voxels]
constexpr double kMaxColumnVoxels = 16777216.0;  // 2^24 voxels per column at most
constexpr double kCoverageEps = 1e-6;

int64_t floorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// Bilinear sample of the height field at fractional sample indices (fx, fy), clamped to the grid.
double sampleHeight(const Grid<float>& h, double fx, double fy) {
  const int nx = h.nx(), ny = h.ny();
  fx = std::clamp(fx, 0.0, double(nx - 1));
  fy = std::clamp(fy, 0.0, double(ny - 1));
  const int i0 = std::min(static_cast<int>(fx), std::max(nx - 2, 0));
  const int j0 = std::min(static_cast<int>(fy), std::max(ny - 2, 0));
  const int i1 = std::min(i0 + 1, nx - 1), j1 = std::min(j0 + 1, ny - 1);
  const double tx = fx - i0, ty = fy - j0;
  const double a = h(i0, j0) + (double(h(i1, j0)) - h(i0, j0)) * tx;
  const double b = h(i0, j1) + (double(h(i1, j1)) - h(i0, j1)) * tx;
  return a + (b - a) * ty;
}

/// One voxel column of the ground: the voxels [lo, hi] touch the ground, [fullLo, fullHi] are
/// entirely inside it (empty ranges when lo > hi or fullLo > fullHi).
struct Column {
  double surface = 0.0;  // [m], clipped
  int32_t lo = 1, hi = 0, fullLo = 1, fullHi = 0;
};

Column makeColumn(double surface, double bottom, double vs) {
  Column c;
  surface = std::min(surface, bottom + kMaxColumnVoxels * vs);
  c.surface = surface;
  if (!(surface > bottom)) return c;
  c.lo = static_cast<int32_t>(std::floor(bottom / vs - 0.5) + 1.0);
  c.hi = static_cast<int32_t>(std::ceil(surface / vs + 0.5) - 1.0);
  c.fullLo = static_cast<int32_t>(std::ceil(bottom / vs + 0.5));
  c.fullHi = static_cast<int32_t>(std::floor(surface / vs - 0.5));
  return c;
}

/// Fraction of the height of voxel k (centre k*vs) lying between bottom and surface, snapped to
/// exactly 0 or 1 within kCoverageEps.
float coverage(int32_t k, double surface, double bottom, double vs) {
  const double zc = k * vs;
  const double f = (std::min(surface, zc + 0.5 * vs) - std::max(bottom, zc - 0.5 * vs)) / vs;
  if (f <= kCoverageEps) return 0.0f;
  if (f >= 1.0 - kCoverageEps) return 1.0f;
  return static_cast<float>(f);
}

void validate(const Grid<float>& height, double voxelSize, double bottom) {
  const GridGeometry& g = height.geometry();
  if (g.nx <= 0 || g.ny <= 0 || height.size() != g.count()) {
    throw InputError("height", "height grid is empty (" + std::to_string(g.nx) + " x " + std::to_string(g.ny) + ")");
  }
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0 && g.cellSize.y > 0) ||
      !isFinite(g.origin)) {
    throw InputError("height.geometry", "cell size must be positive and finite and the origin finite, got cell (" +
                                            std::to_string(g.cellSize.x) + ", " + std::to_string(g.cellSize.y) + ")");
  }
  if (!(std::isfinite(voxelSize) && voxelSize > 0)) {
    throw InputError("voxelSize", "voxel size must be positive and finite, got " + std::to_string(voxelSize));
  }
  if (!std::isfinite(bottom)) throw InputError("bottom", "bottom is not finite");
  if (std::abs(bottom / voxelSize) > 1e9) {
    throw InputError(
        "bottom", "bottom " + std::to_string(bottom) + " m is too far from 0 for voxels of " + std::to_string(voxelSize) + " m");
  }
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (!std::isfinite(height(i, j))) {
        throw InputError("height", "height at (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
      }
    }
  }
}

/// The image of a VDB file, as openvdb::io::File would write it (same seekable layout, grid
/// offsets and compression), built in memory so that writing it can be checked.
class MemoryArchive : public openvdb::io::Archive {
 public:
  std::string image(const openvdb::GridPtrVec& grids) const {
    std::ostringstream os(std::ios_base::out | std::ios_base::binary);
    openvdb::GridCPtrVec constGrids(grids.begin(), grids.end());
    openvdb::io::Archive::write(os, constGrids, /*seekable=*/true);
    std::string bytes = std::move(os).str();
    stampContentUuid(bytes);
    return bytes;
  }

 private:
  /// OpenVDB stamps every archive with a random UUID (header bytes 21..56, after the magic, the
  /// three version numbers and the grid-offsets flag); Atoll derives it from the bytes that
  /// follow, so the same grids give the same file and different grids different UUIDs.
  static void stampContentUuid(std::string& bytes) {
    constexpr std::size_t kUuidAt = 8 + 4 + 4 + 4 + 1, kUuidSize = 36;
    if (bytes.size() < kUuidAt + kUuidSize) throw IoError("VDB archive image is shorter than its header");
    std::uint64_t h[2] = {0xcbf29ce484222325ull, 0x84222325cbf29ce4ull};  // two FNV-1a streams
    for (std::size_t k = kUuidAt + kUuidSize; k < bytes.size(); ++k) {
      const auto c = static_cast<unsigned char>(bytes[k]);
      h[0] = (h[0] ^ c) * 0x100000001b3ull;
      h[1] = (h[1] ^ (c ^ 0x5a)) * 0x100000001b3ull;
    }
    char hex[33];
    std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h[0]),
                  static_cast<unsigned long long>(h[1]));
    hex[12] = '5';                          // version 5: name-based
    hex[16] = "89ab"[(hex[16] - '0') & 3];  // RFC 4122 variant
    const std::string s(hex, 32);
    const std::string uuid =
        s.substr(0, 8) + "-" + s.substr(8, 4) + "-" + s.substr(12, 4) + "-" + s.substr(16, 4) + "-" + s.substr(20, 12);
    bytes.replace(kUuidAt, kUuidSize, uuid);
  }
};

/// Writes grids ZIP + active-mask compressed (never Blosc) to `path`; a failed or short write
/// is an IoError naming the path and the reason.
void writeGridFile(const std::string& path, const openvdb::GridPtrVec& grids) {
  MemoryArchive archive;
  archive.setCompression(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
  detail::writeBytes(path, archive.image(grids), "VDB");
}

}  // namespace

void writeHeightFieldVdb(const std::string& path, const Grid<float>& height, double voxelSize, double bottom) {
  validate(height, voxelSize, bottom);
  const GridGeometry& g = height.geometry();
  const double vs = voxelSize;
  // Voxel columns whose centres lie within the grid's extent.
  const double na_ = std::floor((g.nx - 1) * g.cellSize.x / vs + 1e-9) + 1.0;
  const double nb_ = std::floor((g.ny - 1) * g.cellSize.y / vs + 1e-9) + 1.0;
  if (na_ * nb_ > double(1 << 30)) {
    throw InputError("voxelSize", "voxel size " + std::to_string(vs) + " m needs " + std::to_string(na_) + " x " +
                                      std::to_string(nb_) + " voxel columns (at most 2^30)");
  }
  const int na = static_cast<int>(na_), nb = static_cast<int>(nb_);

  std::vector<Column> columns(static_cast<std::size_t>(na) * static_cast<std::size_t>(nb));
  tbb::parallel_for(tbb::blocked_range<int>(0, nb), [&](const tbb::blocked_range<int>& r) {
    for (int b = r.begin(); b != r.end(); ++b) {
      for (int a = 0; a < na; ++a) {
        const double s = sampleHeight(height, a * vs / g.cellSize.x, b * vs / g.cellSize.y);
        columns[static_cast<std::size_t>(b) * na + a] = makeColumn(s, bottom, vs);
      }
    }
  });

  ensureOpenVdb();
  try {
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    // Left GRID_UNKNOWN on purpose: OpenVDB drops ZIP compression for fog volumes and level sets.
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(vs);
    xform->postTranslate(openvdb::Vec3d(g.origin.x, g.origin.y, 0.0));
    grid->setTransform(xform);
    grid->insertMeta("atoll:bottom", openvdb::DoubleMetadata(bottom));

    openvdb::FloatTree& tree = grid->tree();
    openvdb::FloatGrid::Accessor acc = grid->getAccessor();
    // Leaf-aligned 8x8 blocks of columns: the part of the block that is entirely inside the
    // ground becomes constant tiles, the rest (surface and bottom shells) explicit voxels.
    for (int bb = 0; bb < nb; bb += kLeafDim) {
      for (int ba = 0; ba < na; ba += kLeafDim) {
        const int ea = std::min(ba + kLeafDim, na), eb = std::min(bb + kLeafDim, nb);
        int64_t tileLo = 1, tileHi = 0;
        if (ea - ba == kLeafDim && eb - bb == kLeafDim) {
          int64_t lo = std::numeric_limits<int64_t>::min(), hi = std::numeric_limits<int64_t>::max();
          for (int b = bb; b < eb; ++b) {
            for (int a = ba; a < ea; ++a) {
              const Column& c = columns[static_cast<std::size_t>(b) * na + a];
              lo = std::max<int64_t>(lo, c.fullLo);
              hi = std::min<int64_t>(hi, c.fullHi);
            }
          }
          if (lo <= hi) {
            tileLo = floorDiv(lo + kLeafDim - 1, kLeafDim) * kLeafDim;
            tileHi = floorDiv(hi + 1, kLeafDim) * kLeafDim - 1;
          }
          if (tileLo <= tileHi) {
            tree.sparseFill(
                openvdb::CoordBBox(openvdb::Coord(ba, bb, static_cast<int32_t>(tileLo)),
                                   openvdb::Coord(ba + kLeafDim - 1, bb + kLeafDim - 1, static_cast<int32_t>(tileHi))),
                1.0f, true);
            acc.clear();
          }
        }
        for (int b = bb; b < eb; ++b) {
          for (int a = ba; a < ea; ++a) {
            const Column& c = columns[static_cast<std::size_t>(b) * na + a];
            for (int64_t k = c.lo; k <= c.hi; ++k) {
              if (k >= tileLo && k <= tileHi) {
                k = tileHi;
                continue;
              }
              const float v = coverage(static_cast<int32_t>(k), c.surface, bottom, vs);
              if (v > 0.0f) acc.setValue(openvdb::Coord(a, b, static_cast<int32_t>(k)), v);
            }
          }
        }
      }
    }
    openvdb::tools::prune(tree);

    writeGridFile(path, openvdb::GridPtrVec{grid});
  } catch (const IoError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot write VDB file '" + path + "': " + e.what());
  }
}

VdbSummary readVdbSummary(const std::string& path) {
  ensureOpenVdb();
  VdbSummary summary;
  try {
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridPtrVecPtr grids = file.getGrids();
    file.close();
    for (const openvdb::GridBase::Ptr& grid : *grids) {
      VdbGridSummary s;
      s.name = grid->getName();
      s.type = grid->valueType();
      s.activeVoxelCount = grid->activeVoxelCount();
      s.voxelSize = grid->voxelSize()[0];
      if (const auto meta = grid->getMetadata<openvdb::StringMetadata>("file_compression")) {
        s.compression = meta->value();
      }
      const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
      if (!box.empty() && s.activeVoxelCount > 0) {
        const openvdb::Vec3d lo = box.min().asVec3d() - openvdb::Vec3d(0.5);
        const openvdb::Vec3d hi = box.max().asVec3d() + openvdb::Vec3d(0.5);
        for (int k = 0; k < 3; ++k) {
          s.worldMin[k] = std::numeric_limits<double>::infinity();
          s.worldMax[k] = -std::numeric_limits<double>::infinity();
        }
        for (int corner = 0; corner < 8; ++corner) {
          const openvdb::Vec3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
          const openvdb::Vec3d w = grid->transform().indexToWorld(p);
          for (int k = 0; k < 3; ++k) {
            s.worldMin[k] = std::min(s.worldMin[k], w[k]);
            s.worldMax[k] = std::max(s.worldMax[k], w[k]);
          }
        }
      }
      summary.grids.push_back(std::move(s));
    }
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot read VDB file '" + path + "': " + e.what());
  }
  return summary;
}

}  // namespace Atoll::io

// -------------------------------------------------------------------------------------------
// Dense voxel grids <-> sparse VDB grids

namespace Atoll::io {
namespace {

constexpr float kInactiveTolerance = 1e-6f;            // |v| at most this is left inactive
constexpr int64_t kMaxDenseVoxels = int64_t(1) << 25;  // dense reads of VDB grids

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return std::to_string(v);
}

void validateVoxelGrid(const Grid3Geometry& g, std::size_t count, const std::string& field) {
  if (g.nx <= 0 || g.ny <= 0 || g.nz <= 0 || count != g.count()) {
    throw InputError(field, "grid is empty or inconsistent (" + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
                                std::to_string(g.nz) + " voxels, " + std::to_string(count) + " values)");
  }
  if (!(std::isfinite(g.voxelSize) && g.voxelSize > 0.0)) {
    throw InputError(field + ".geometry.voxelSize", "voxel size must be positive and finite, got " + fmt(g.voxelSize));
  }
  if (!(std::isfinite(g.origin.x) && std::isfinite(g.origin.y) && std::isfinite(g.origin.z))) {
    throw InputError(field + ".geometry.origin",
                     "origin must be finite, got (" + fmt(g.origin.x) + ", " + fmt(g.origin.y) + ", " + fmt(g.origin.z) + ")");
  }
}

std::string voxelName(const Grid3Geometry& g, std::size_t index) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t k = index / layer, j = (index % layer) / std::size_t(g.nx), i = index % std::size_t(g.nx);
  return "(" + std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")";
}

openvdb::math::Transform::Ptr voxelTransform(const Grid3Geometry& g) {
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(g.voxelSize);
  xform->postTranslate(openvdb::Vec3d(g.origin.x, g.origin.y, g.origin.z));
  return xform;
}

openvdb::CoordBBox indexBox(const Grid3Geometry& g) {
  return openvdb::CoordBBox(openvdb::Coord(0, 0, 0), openvdb::Coord(g.nx - 1, g.ny - 1, g.nz - 1));
}

// ---- Checked reading -------------------------------------------------------------------------
// OpenVDB 10 trusts the sizes and counts in a file: a truncated or bit-flipped file makes it
// allocate what the bytes claim (a string or zip chunk of up to 2^63 bytes, a node per claimed
// child), loop on a failed stream, or throw from inside RootNode::readTopology after a child
// node was allocated and before it was linked into the tree (the node, ~0.5 MB, leaks).
// So the file is read into memory and its layout walked first, for the one grid asked for:
// header, descriptors, the grid's compression, metadata (skipped), transform, topology and leaf
// buffers, every size checked against the bytes that are there and every ZIP chunk inflated to
// exactly the size OpenVDB will expect. Only then does OpenVDB read that grid, from the same
// bytes in memory (no second open, no memory mapping, no delay-load metadata), and it can then
// neither throw, nor leak, nor allocate more than the checked topology implies.

constexpr uint32_t kMinFileVersion = openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION;  // 222
constexpr uint64_t kMaxTreeBytes = uint64_t(1) << 30;  // nodes a checked file may make OpenVDB allocate

struct ValueLayout {
  std::size_t size = 0;    ///< bytes of one value in memory, tiles, backgrounds, inactive values
  std::size_t stored = 0;  ///< bytes of one value in node arrays
  std::size_t half = 0;    ///< bytes of one value in node arrays of a "_HalfFloat" grid
};

/// What the scan established about the grid to read.
struct CheckedGrid {
  std::string treeType;  ///< e.g. "Tree_vec3s_5_4_3" (without the "_HalfFloat" suffix)
  bool half = false;
  uint32_t fileVersion = 0, libMajor = 0, libMinor = 0;
  uint32_t compression = 0;
  std::size_t transformPos = 0, blockPos = 0;
};

class VdbScan {
 public:
  VdbScan(const std::string& data, const std::string& path, const std::string& grid) : d_(data), path_(path), grid_(grid) {}

  [[noreturn]] void fail(const std::string& why) const {
    throw IoError("cannot read grid '" + grid_ + "' of VDB file '" + path_ + "': " + why);
  }

  /// Finds grid `grid_` (the first descriptor of that name, as File::readGrid does) and checks
  /// every byte OpenVDB will read for it; nullopt if there is none. `layoutOf` gives the value
  /// layout of the tree types the caller reads; a grid of another type is returned unchecked
  /// (only its type is used, for the caller's type error).
  std::optional<CheckedGrid> scan(const std::function<std::optional<ValueLayout>(const std::string&)>& layoutOf) {
    CheckedGrid g;
    // Header (io::Archive::readHeader).
    if (d_.size() < 8 || get<int64_t>("magic") != int64_t(openvdb::OPENVDB_MAGIC)) fail("not a VDB file");
    g.fileVersion = get<uint32_t>("file version");
    if (g.fileVersion < kMinFileVersion || g.fileVersion > openvdb::OPENVDB_FILE_VERSION) {
      fail("file format version " + std::to_string(g.fileVersion) + " is not supported (" + std::to_string(kMinFileVersion) +
           " to " + std::to_string(openvdb::OPENVDB_FILE_VERSION) + ")");
    }
    g.libMajor = get<uint32_t>("library version");
    g.libMinor = get<uint32_t>("library version");
    if (get<uint8_t>("grid offsets flag") != 1) fail("the file has no grid offsets (written to a stream)");
    skip(36, "UUID");
    skipMetadata("file metadata");
    const int32_t gridCount = get<int32_t>("grid count");
    if (gridCount < 0) fail("negative grid count");
    // Descriptors (io::GridDescriptor::read); each is followed by its grid, skipped via endPos.
    std::optional<std::pair<std::string, bool>> found;  // tree type, half
    int64_t gridPos = 0, blockPos = 0, endPos = 0;
    for (int32_t n = 0; n < gridCount && !found; ++n) {
      const std::string unique = str("grid name");
      std::string type = str("grid type");
      const std::string parent = str("instance parent");
      const int64_t gp = get<int64_t>("grid position"), bp = get<int64_t>("block position"), ep = get<int64_t>("end position");
      const int64_t here = int64_t(at_), size = int64_t(d_.size());
      if (!(gp >= here && gp <= bp && bp <= ep && ep <= size)) {
        fail("grid " + std::to_string(n) + " claims bytes " + std::to_string(gp) + " to " + std::to_string(ep) +
             (ep > size ? " beyond the end of the file (" + std::to_string(size) + " bytes): it is truncated"
                        : ", which is inconsistent"));
      }
      const std::string name = unique.substr(0, unique.find('\x1e'));  // GridDescriptor::stripSuffix
      if (name == grid_) {
        bool half = false;
        const std::string suffix = "_HalfFloat";
        if (type.size() > suffix.size() && type.compare(type.size() - suffix.size(), suffix.size(), suffix) == 0) {
          type.resize(type.size() - suffix.size());
          half = true;
        }
        if (!parent.empty()) fail("instanced grids are not supported");
        found = std::make_pair(type, half);
        gridPos = gp;
        blockPos = bp;
        endPos = ep;
      }
      at_ = std::size_t(ep);
    }
    if (!found) return std::nullopt;
    g.treeType = found->first;
    g.half = found->second;
    const std::optional<ValueLayout> layout = layoutOf(g.treeType);
    if (!layout) return g;  // a type the caller does not read: its own error names the type
    value_ = *layout;
    if (g.half) value_.stored = value_.half;
    half_ = g.half;
    // The grid (io::Archive::readGrid).
    at_ = std::size_t(gridPos);
    g.compression = get<uint32_t>("compression flags");
    compression_ = g.compression;
    if (compression_ & ~uint32_t(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK)) {
      fail("unknown compression flags " + std::to_string(compression_));
    }
    skipMetadata("grid metadata");
    g.transformPos = at_;
    skipTransform();
    // Topology (Tree::readTopology, RootNode::readTopology, InternalNode/LeafNode::readTopology).
    (void)get<int32_t>("buffer count");
    skip(value_.size, "background value");
    const uint32_t numTiles = get<uint32_t>("tile count"), numChildren = get<uint32_t>("child count");
    std::set<std::array<int32_t, 3>> keys;
    constexpr int32_t kRootChildDim = 4096;  // Internal5 of Internal4 of 8^3 leaves
    auto key = [&](const char* what) {
      std::array<int32_t, 3> c{get<int32_t>(what), get<int32_t>(what), get<int32_t>(what)};
      for (int32_t v : c) {
        if (v % kRootChildDim != 0) fail(std::string(what) + " (" + std::to_string(v) + ") is not node aligned");
      }
      if (!keys.insert(c).second) fail(std::string(what) + " is repeated");
      return c;
    };
    for (uint32_t n = 0; n < numTiles; ++n) {
      key("root tile origin");
      skip(value_.size, "root tile value");
      if (get<uint8_t>("root tile state") > 1) fail("root tile state is not a boolean");
    }
    for (uint32_t n = 0; n < numChildren; ++n) {
      key("root child origin");
      internal(5, 2);
    }
    if (at_ != std::size_t(blockPos)) fail("topology does not end where the voxel data begins");
    for (uint64_t n = 0; n < leaves_; ++n) {
      const std::size_t active = mask(64, "leaf value mask");
      values(512, 64, active);
    }
    if (at_ != std::size_t(endPos)) fail("voxel data does not end where the grid ends");
    g.blockPos = std::size_t(blockPos);
    return g;
  }

 private:
  void need(uint64_t n, const char* what) const {
    if (n > d_.size() - at_) {
      fail(std::string(what) + " needs " + std::to_string(n) + " bytes at offset " + std::to_string(at_) + ", the file has " +
           std::to_string(d_.size()) + ": it is truncated or corrupt");
    }
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, d_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    if constexpr (std::endian::native == std::endian::big) static_assert(sizeof(T) == 0, "VDB files are little endian");
    return v;
  }
  void skip(uint64_t n, const char* what) {
    need(n, what);
    at_ += std::size_t(n);
  }
  std::string str(const char* what) {
    const uint32_t n = get<uint32_t>(what);
    need(n, what);
    std::string s = d_.substr(at_, n);
    at_ += n;
    return s;
  }
  /// MetaMap::readMeta; the values are skipped by their recorded size (OpenVDB is never given them).
  void skipMetadata(const char* what) {
    const uint32_t count = get<uint32_t>(what);
    for (uint32_t n = 0; n < count; ++n) {
      (void)str(what);
      (void)str(what);
      skip(get<uint32_t>(what), what);
    }
  }
  /// math::Transform::read for the linear maps (the only ones a dense read accepts).
  void skipTransform() {
    const std::string type = str("transform type");
    std::size_t bytes = 0;
    if (type == "UniformScaleMap" || type == "ScaleMap")
      bytes = 5 * 24;
    else if (type == "UniformScaleTranslateMap" || type == "ScaleTranslateMap")
      bytes = 6 * 24;
    else if (type == "TranslationMap")
      bytes = 24;
    else if (type == "AffineMap" || type == "UnitaryMap")
      bytes = 128;
    else
      fail("transform '" + type + "' is not supported (a linear transform is needed)");
    need(bytes, "transform");
    for (std::size_t k = 0; k < bytes; k += 8) {
      double v;
      std::memcpy(&v, d_.data() + at_ + k, 8);
      if (!std::isfinite(v)) fail("transform holds a non-finite number");
    }
    at_ += bytes;
  }
  /// NodeMask::load of `bytes` bytes; returns the number of bits on.
  std::size_t mask(std::size_t bytes, const char* what, std::vector<uint64_t>* words = nullptr) {
    need(bytes, what);
    std::size_t on = 0;
    if (words) words->resize(bytes / 8);
    for (std::size_t k = 0; k < bytes; k += 8) {
      uint64_t w;
      std::memcpy(&w, d_.data() + at_ + k, 8);
      on += std::size_t(std::popcount(w));
      if (words) (*words)[k / 8] = w;
    }
    at_ += bytes;
    return on;
  }
  /// io::readCompressedValues of `count` values of a node whose value mask has `active` bits on.
  void values(std::size_t count, std::size_t maskBytes, std::size_t active) {
    const int8_t meta = get<int8_t>("node value metadata");
    if (meta < 0 || meta > 6) fail("node value metadata " + std::to_string(int(meta)) + " is unknown");
    if (meta == 2 || meta == 4 || meta == 5) skip(value_.size, "inactive value");
    if (meta == 5) skip(value_.size, "inactive value");
    if (meta == 3 || meta == 4 || meta == 5) skip(maskBytes, "selection mask");
    const bool maskCompressed = compression_ & openvdb::io::COMPRESS_ACTIVE_MASK;
    const std::size_t stored = (maskCompressed && meta != 6) ? active : count;
    const uint64_t bytes = uint64_t(stored) * value_.stored;
    if (half_ && stored == 0) return;  // io::HalfReader reads nothing at all for no values
    if (!(compression_ & (openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_BLOSC))) {
      skip(bytes, "node values");
      return;
    }
    if (compression_ & openvdb::io::COMPRESS_BLOSC) {
      bloscChunk(bytes);
      return;
    }
    const int64_t zipped = get<int64_t>("zip chunk size");
    if (zipped <= 0) {
      if (zipped == std::numeric_limits<int64_t>::min() || uint64_t(-zipped) != bytes) {
        fail("an uncompressed chunk of " + std::to_string(zipped) + " bytes, " + std::to_string(bytes) + " expected");
      }
      skip(bytes, "node values");
      return;
    }
    need(uint64_t(zipped), "zip chunk");
    scratch_.resize(std::max<std::size_t>(bytes, 1));
    uLongf out = uLongf(bytes);
    const int status = uncompress(reinterpret_cast<Bytef*>(scratch_.data()), &out,
                                  reinterpret_cast<const Bytef*>(d_.data() + at_), uLong(zipped));
    if (status != Z_OK || out != bytes) fail("a zip chunk does not inflate to the " + std::to_string(bytes) + " bytes expected");
    at_ += std::size_t(zipped);
  }
  /// io::bloscFromStream: a chunk whose Blosc header (16 bytes: version, flags, type size, then
  /// little-endian uncompressed, block and compressed sizes) must promise exactly the bytes the
  /// node needs and span exactly the chunk. The payload is left to Blosc when OpenVDB reads the
  /// grid, after the whole topology has been checked and is owned by the grid (nothing leaks).
  void bloscChunk(uint64_t bytes) {
    const int64_t chunk = get<int64_t>("blosc chunk size");
    if (chunk <= 0) {
      if (chunk == std::numeric_limits<int64_t>::min() || uint64_t(-chunk) != bytes)
        fail("an uncompressed chunk of " + std::to_string(chunk) + " bytes, " + std::to_string(bytes) + " expected");
      skip(bytes, "node values");
      return;
    }
    need(uint64_t(chunk), "blosc chunk");
    if (chunk < 16) fail("a blosc chunk of " + std::to_string(chunk) + " bytes is shorter than its header");
    uint32_t uncompressed = 0, compressed = 0;
    std::memcpy(&uncompressed, d_.data() + at_ + 4, 4);
    std::memcpy(&compressed, d_.data() + at_ + 12, 4);
    if (uncompressed != bytes || compressed != uint64_t(chunk))
      fail("a blosc chunk promises " + std::to_string(uncompressed) + " bytes in " + std::to_string(compressed) + ", " +
           std::to_string(bytes) + " in " + std::to_string(chunk) + " expected");
    at_ += std::size_t(chunk);
  }

  /// InternalNode<..., log2>::readTopology at tree level `level` (2: below the root, 1: above leaves).
  void internal(int log2, int level) {
    const std::size_t n = std::size_t(1) << (3 * log2), maskBytes = n / 8;
    nodeBytes_ += n * std::max<std::size_t>(8, value_.size) + 2 * maskBytes;
    if (nodeBytes_ > kMaxTreeBytes) fail("the tree would take more than 1 GiB of memory");
    std::vector<uint64_t> child, value;
    mask(maskBytes, "child mask", &child);
    const std::size_t active = mask(maskBytes, "value mask", &value);
    for (std::size_t k = 0; k < child.size(); ++k) {
      if (child[k] & value[k]) fail("a node's child and value masks overlap");
    }
    values(n, maskBytes, active);
    for (std::size_t k = 0; k < child.size(); ++k) {
      for (int b = 0; b < 64; ++b) {
        if (!((child[k] >> b) & 1u)) continue;
        if (level == 2) {
          internal(4, 1);
        } else {
          nodeBytes_ += 512 * value_.size + 64;
          if (nodeBytes_ > kMaxTreeBytes) fail("the tree would take more than 1 GiB of memory");
          mask(64, "leaf value mask");
          ++leaves_;
        }
      }
    }
  }

  const std::string& d_;
  const std::string& path_;
  const std::string& grid_;
  std::size_t at_ = 0;
  uint32_t compression_ = 0;
  bool half_ = false;
  ValueLayout value_;
  uint64_t leaves_ = 0, nodeBytes_ = 0;
  std::string scratch_;
};

std::string readWholeFile(const std::string& path, const std::string& grid) {
  errno = 0;
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    throw IoError("cannot read grid '" + grid + "' of VDB file '" + path + "': " + std::strerror(errno ? errno : ENOENT));
  }
  std::ostringstream ss;
  ss << file.rdbuf();
  if (file.bad() || ss.fail()) {
    if (ss.str().empty())
      throw IoError("cannot read grid '" + grid + "' of VDB file '" + path + "': the file is empty or unreadable");
    throw IoError("cannot read grid '" + grid + "' of VDB file '" + path + "': read error");
  }
  return std::move(ss).str();
}

/// Value layouts of the tree types the dense readers accept.
std::optional<ValueLayout> layoutOf(const std::string& treeType) {
  if (treeType == "Tree_float_5_4_3") return ValueLayout{4, 4, 2};
  if (treeType == "Tree_double_5_4_3") return ValueLayout{8, 8, 2};
  if (treeType == "Tree_vec3s_5_4_3") return ValueLayout{12, 12, 6};
  if (treeType == "Tree_vec3d_5_4_3") return ValueLayout{24, 24, 6};
  return std::nullopt;
}

/// Reads grid `name` of the file after checking its bytes (see above), or throws IoError naming
/// the path and the grid. A grid of another type than float, double, vec3s or vec3d comes back
/// empty of voxels (only its type is read), for the caller's type error.
openvdb::GridBase::Ptr readNamedGrid(const std::string& path, const std::string& name) {
  ensureOpenVdb();
  std::string data = readWholeFile(path, name);
  VdbScan scan(data, path, name);
  const std::optional<CheckedGrid> g = scan.scan(layoutOf);
  if (!g) throw IoError("VDB file '" + path + "' has no grid named '" + name + "'");
  if (!openvdb::GridBase::isRegistered(g->treeType)) {
    scan.fail("grid type '" + g->treeType + "' is unknown");
  }
  openvdb::GridBase::Ptr grid = openvdb::GridBase::createGrid(g->treeType);
  if (!layoutOf(g->treeType)) return grid;
  try {
    grid->setName(name);
    grid->setSaveFloatAsHalf(g->half);
    std::istringstream is(std::move(data), std::ios_base::in | std::ios_base::binary);
    openvdb::io::setVersion(is, openvdb::VersionId(g->libMajor, g->libMinor), g->fileVersion);
    openvdb::io::setDataCompression(is, g->compression);
    openvdb::io::setHalfFloat(is, g->half);
    openvdb::io::setGridClass(is, openvdb::GRID_UNKNOWN);
    is.seekg(std::streamoff(g->transformPos));
    grid->readTransform(is);
    grid->readTopology(is);
    is.seekg(std::streamoff(g->blockPos));
    grid->readBuffers(is);
    if (!is) scan.fail("stream error while reading the checked grid");
  } catch (const IoError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    scan.fail(e.what());
  }
  return grid;
}

/// The dense geometry of a grid's active bounding box; checks the box and the transform.
template <class GridT>
std::pair<Grid3Geometry, openvdb::CoordBBox> denseBox(const GridT& grid, const std::string& path, const std::string& name) {
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty() || grid.activeVoxelCount() == 0) {
    throw IoError("grid '" + name + "' of VDB file '" + path + "' has no active voxel");
  }
  // OpenVDB's dense copy splits the box at (min + max) / 2 in 32-bit arithmetic (CoordBBox's TBB
  // splitting constructor), which overflows for coordinates of 2^30 or more.
  constexpr int32_t kMaxIndex = int32_t(1) << 30;
  for (int a = 0; a < 3; ++a) {
    if (box.min()[a] <= -kMaxIndex || box.max()[a] >= kMaxIndex) {
      throw IoError("grid '" + name + "' of VDB file '" + path + "' has active voxels at index " +
                    std::to_string(box.min()[a] <= -kMaxIndex ? box.min()[a] : box.max()[a]) +
                    ", beyond the +-2^30 a dense read supports");
    }
  }
  // Extents in 64 bits: a box spanning the whole index range overflows Coord arithmetic.
  const int64_t dx = int64_t(box.max().x()) - box.min().x() + 1, dy = int64_t(box.max().y()) - box.min().y() + 1,
                dz = int64_t(box.max().z()) - box.min().z() + 1;
  if (double(dx) * double(dy) * double(dz) > double(kMaxDenseVoxels)) {
    throw InputError("gridName", "VDB grid '" + name + "' of '" + path + "' spans " + std::to_string(dx) + "x" +
                                     std::to_string(dy) + "x" + std::to_string(dz) + " voxels; at most " +
                                     std::to_string(kMaxDenseVoxels) + " can be read densely");
  }
  const openvdb::Coord dim(static_cast<int32_t>(dx), static_cast<int32_t>(dy), static_cast<int32_t>(dz));
  const openvdb::math::Transform& xf = grid.transform();
  const openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0.0));
  const openvdb::Vec3d ex = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - o;
  const openvdb::Vec3d ey = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - o;
  const openvdb::Vec3d ez = xf.indexToWorld(openvdb::Vec3d(0, 0, 1)) - o;
  const double vs = ex.x();
  const double tol = 1e-9 * std::abs(vs);
  const bool aligned = xf.isLinear() && vs > 0.0 && std::isfinite(vs) && std::abs(ex.y()) <= tol && std::abs(ex.z()) <= tol &&
                       std::abs(ey.x()) <= tol && std::abs(ey.z()) <= tol && std::abs(ez.x()) <= tol && std::abs(ez.y()) <= tol &&
                       std::abs(ey.y() - vs) <= 1e-6 * vs && std::abs(ez.z() - vs) <= 1e-6 * vs;
  if (!aligned) {
    throw IoError("grid '" + name + "' of VDB file '" + path + "' has a rotated, sheared, non-uniform or non-linear transform");
  }
  const openvdb::Vec3d first = xf.indexToWorld(box.min().asVec3d());
  Grid3Geometry g;
  g.nx = dim.x();
  g.ny = dim.y();
  g.nz = dim.z();
  g.origin = Vec3(first.x(), first.y(), first.z());
  g.voxelSize = vs;
  return {g, box};
}

bool finiteValue(float v) { return std::isfinite(v); }
bool finiteValue(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

template <class GridT, class OutT, class Convert>
Grid3<OutT> readDense(const openvdb::GridBase::Ptr& base, const std::string& path, const std::string& name, Convert convert) {
  const typename GridT::Ptr grid = openvdb::gridPtrCast<GridT>(base);
  const auto [g, box] = denseBox(*grid, path, name);
  using ValueT = typename GridT::ValueType;
  openvdb::tools::Dense<ValueT, openvdb::tools::LayoutXYZ> dense(box);
  openvdb::tools::copyToDense(*grid, dense);
  Grid3<OutT> out(g);
  const ValueT* src = dense.data();
  for (std::size_t n = 0; n < out.size(); ++n) {
    out.values()[n] = convert(src[n]);
    if (!finiteValue(out.values()[n])) {
      throw IoError("grid '" + name + "' of VDB file '" + path + "' holds a non-finite value at voxel " + voxelName(g, n));
    }
  }
  return out;
}

}  // namespace

void writeDensityVdb(const std::string& path, const std::vector<std::pair<std::string, const Grid3<float>*>>& grids) {
  if (grids.empty()) throw InputError("grids", "no grid to write");
  std::set<std::string> names;
  for (std::size_t n = 0; n < grids.size(); ++n) {
    const std::string field = "grids[" + std::to_string(n) + "]";
    const auto& [name, grid] = grids[n];
    if (name.empty()) throw InputError(field + ".name", "grid name is empty");
    if (!names.insert(name).second) throw InputError(field + ".name", "grid name '" + name + "' is repeated");
    if (grid == nullptr) throw InputError(field, "grid '" + name + "' is null");
    validateVoxelGrid(grid->geometry(), grid->size(), field + " ('" + name + "')");
    const std::vector<float>& v = grid->values();
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        throw InputError(field + " ('" + name + "')",
                         "value at voxel " + voxelName(grid->geometry(), i) + " is " + fmt(v[i]) + ", not finite");
      }
    }
  }
  ensureOpenVdb();
  try {
    openvdb::GridPtrVec out;
    for (const auto& [name, grid] : grids) {
      const Grid3Geometry& g = grid->geometry();
      openvdb::FloatGrid::Ptr vdb = openvdb::FloatGrid::create(0.0f);
      vdb->setName(name);
      vdb->setGridClass(openvdb::GRID_UNKNOWN);  // not a fog volume: OpenVDB would drop ZIP
      vdb->setTransform(voxelTransform(g));
      // Dense only reads here; its constructor takes a non-const pointer.
      using DenseF = openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ>;
      const DenseF dense(indexBox(g), const_cast<float*>(grid->data()));
      openvdb::tools::copyFromDense(dense, *vdb, kInactiveTolerance);
      openvdb::tools::prune(vdb->tree());
      out.push_back(vdb);
    }
    writeGridFile(path, out);
  } catch (const IoError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot write VDB file '" + path + "': " + e.what());
  }
}

void writeVectorVdb(const std::string& path, const std::string& gridName, const Grid3<Vec3>& grid) {
  if (gridName.empty()) throw InputError("gridName", "grid name is empty");
  validateVoxelGrid(grid.geometry(), grid.size(), "grid ('" + gridName + "')");
  std::vector<openvdb::Vec3s> values(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const Vec3& v = grid.values()[i];
    if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z))) {
      throw InputError("grid ('" + gridName + "')", "value at voxel " + voxelName(grid.geometry(), i) + " is (" + fmt(v.x) +
                                                        ", " + fmt(v.y) + ", " + fmt(v.z) + "), not finite");
    }
    values[i] = openvdb::Vec3s(float(v.x), float(v.y), float(v.z));
  }
  ensureOpenVdb();
  try {
    const Grid3Geometry& g = grid.geometry();
    openvdb::Vec3SGrid::Ptr vdb = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vdb->setName(gridName);
    vdb->setGridClass(openvdb::GRID_UNKNOWN);
    vdb->setTransform(voxelTransform(g));
    const openvdb::tools::Dense<openvdb::Vec3s, openvdb::tools::LayoutXYZ> dense(indexBox(g), values.data());
    openvdb::tools::copyFromDense(dense, *vdb, openvdb::Vec3s(0.0f));
    // Every voxel of the grid active (zero vectors too), so the box reads back unchanged.
    openvdb::MaskTree mask(false);
    mask.sparseFill(indexBox(g), true, true);
    vdb->tree().topologyUnion(mask);
    openvdb::tools::prune(vdb->tree());
    writeGridFile(path, openvdb::GridPtrVec{vdb});
  } catch (const IoError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot write VDB file '" + path + "': " + e.what());
  }
}

namespace {

// Runs `read`; OpenVDB's own exceptions become IoError naming the file and the grid.
template <class F>
auto readingGrid(const std::string& path, const std::string& gridName, F&& read) {
  try {
    return read();
  } catch (const IoError&) {
    throw;
  } catch (const InputError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot read grid '" + gridName + "' of VDB file '" + path + "': " + e.what());
  }
}

}  // namespace

Grid3<Vec3> readVdbVectorGrid(const std::string& path, const std::string& gridName) {
  const openvdb::GridBase::Ptr base = readNamedGrid(path, gridName);
  std::optional<Grid3<Vec3>> grid = readingGrid(path, gridName, [&]() -> std::optional<Grid3<Vec3>> {
    if (base->isType<openvdb::Vec3SGrid>()) {
      return readDense<openvdb::Vec3SGrid, Vec3>(base, path, gridName,
                                                 [](const openvdb::Vec3s& v) { return Vec3(v.x(), v.y(), v.z()); });
    }
    if (base->isType<openvdb::Vec3DGrid>()) {
      return readDense<openvdb::Vec3DGrid, Vec3>(base, path, gridName,
                                                 [](const openvdb::Vec3d& v) { return Vec3(v.x(), v.y(), v.z()); });
    }
    return std::nullopt;
  });
  if (grid) return std::move(*grid);
  throw IoError("grid '" + gridName + "' of VDB file '" + path + "' holds " + base->valueType() +
                " values, not a vector grid (vec3s or vec3d)");
}

Grid3<float> readVdbFloatGrid(const std::string& path, const std::string& gridName) {
  const openvdb::GridBase::Ptr base = readNamedGrid(path, gridName);
  std::optional<Grid3<float>> grid = readingGrid(path, gridName, [&]() -> std::optional<Grid3<float>> {
    if (base->isType<openvdb::FloatGrid>()) {
      return readDense<openvdb::FloatGrid, float>(base, path, gridName, [](float v) { return v; });
    }
    if (base->isType<openvdb::DoubleGrid>()) {
      return readDense<openvdb::DoubleGrid, float>(base, path, gridName, [](double v) { return float(v); });
    }
    return std::nullopt;
  });
  if (grid) return std::move(*grid);
  throw IoError("grid '" + gridName + "' of VDB file '" + path + "' holds " + base->valueType() +
                " values, not a scalar grid (float or double)");
}

}  // namespace Atoll::io
