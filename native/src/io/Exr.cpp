/// @file Exr.cpp
/// @brief OpenEXR reading and writing of terrain grids (OpenEXR C++ API).
#include "atoll/io/Exr.h"

#include <ImathBox.h>
#include <ImathVec.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfVecAttribute.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <set>

#include "atoll/core/Error.h"

namespace Atoll::io {
namespace {

constexpr const char* kOriginAttr = "atoll:origin";
constexpr const char* kCellSizeAttr = "atoll:cellSize";

std::string channelField(std::size_t k) { return "channels[" + std::to_string(k) + "]"; }

/// Copies grid rows into a north-up image buffer: image row y holds grid row ny-1-y.
template <class T>
std::vector<T> toNorthUp(const Grid<T>& g) {
  const std::size_t nx = static_cast<std::size_t>(g.nx());
  const std::size_t ny = static_cast<std::size_t>(g.ny());
  std::vector<T> img(nx * ny);
  for (std::size_t y = 0; y < ny; ++y) {
    std::memcpy(img.data() + y * nx, g.data() + (ny - 1 - y) * nx, nx * sizeof(T));
  }
  return img;
}

template <class T>
void fromNorthUp(const std::vector<T>& img, Grid<T>& g) {
  const std::size_t nx = static_cast<std::size_t>(g.nx());
  const std::size_t ny = static_cast<std::size_t>(g.ny());
  for (std::size_t y = 0; y < ny; ++y) {
    std::memcpy(g.data() + (ny - 1 - y) * nx, img.data() + y * nx, nx * sizeof(T));
  }
}

void validate(const std::vector<ExrChannel>& channels, GridGeometry& geometry) {
  if (channels.empty()) throw InputError("channels", "no channel to write (the list is empty)");
  std::set<std::string> names;
  for (std::size_t k = 0; k < channels.size(); ++k) {
    const ExrChannel& c = channels[k];
    const std::string field = channelField(k);
    if (c.name.empty()) throw InputError(field + ".name", "channel name is empty");
    if (!names.insert(c.name).second) {
      throw InputError(field + ".name", "duplicate channel name '" + c.name + "'");
    }
    if ((c.floats == nullptr) == (c.uints == nullptr)) {
      throw InputError(field, "channel '" + c.name + "' must have exactly one of floats or uints set");
    }
    const GridGeometry& g = c.floats ? c.floats->geometry() : c.uints->geometry();
    const std::size_t size = c.floats ? c.floats->size() : c.uints->size();
    if (g.nx <= 0 || g.ny <= 0 || size != g.count()) {
      throw InputError(
          field, "channel '" + c.name + "' has an empty grid (" + std::to_string(g.nx) + " x " + std::to_string(g.ny) + ")");
    }
    if (k == 0) {
      geometry = g;
    } else if (g.nx != geometry.nx || g.ny != geometry.ny) {
      throw InputError(field, "channel '" + c.name + "' is " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                                  " but channel '" + channels[0].name + "' is " + std::to_string(geometry.nx) + " x " +
                                  std::to_string(geometry.ny));
    } else if (!(g.origin == geometry.origin) || !(g.cellSize == geometry.cellSize)) {
      throw InputError(field, "channel '" + c.name + "' has another origin or cell size than channel '" + channels[0].name + "'");
    }
  }
}

}  // namespace

void writeExr(const std::string& path, const std::vector<ExrChannel>& channels) {
  GridGeometry geometry;
  validate(channels, geometry);

  // Flipped copies so that image row 0 is the north edge.
  std::vector<std::vector<float>> floatImages;
  std::vector<std::vector<uint32_t>> uintImages;
  floatImages.reserve(channels.size());
  uintImages.reserve(channels.size());

  try {
    Imf::Header header(geometry.nx, geometry.ny);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.lineOrder() = Imf::INCREASING_Y;
    header.insert(kOriginAttr, Imf::V2dAttribute(Imath::V2d(geometry.origin.x, geometry.origin.y)));
    header.insert(kCellSizeAttr, Imf::V2dAttribute(Imath::V2d(geometry.cellSize.x, geometry.cellSize.y)));

    Imf::FrameBuffer frame;
    const std::size_t nx = static_cast<std::size_t>(geometry.nx);
    for (const ExrChannel& c : channels) {
      if (c.floats) {
        header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
        floatImages.push_back(toNorthUp(*c.floats));
        frame.insert(c.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(floatImages.back().data()), sizeof(float),
                                        sizeof(float) * nx));
      } else {
        header.channels().insert(c.name, Imf::Channel(Imf::UINT));
        uintImages.push_back(toNorthUp(*c.uints));
        frame.insert(c.name, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(uintImages.back().data()), sizeof(uint32_t),
                                        sizeof(uint32_t) * nx));
      }
    }
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(geometry.ny);
  } catch (const std::exception& e) {
    throw IoError("cannot write EXR file '" + path + "': " + e.what());
  }
}

ExrImage readExr(const std::string& path) {
  ExrImage image;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    const long long w = static_cast<long long>(dw.max.x) - dw.min.x + 1;
    const long long h = static_cast<long long>(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || h <= 0 || w * h > (1LL << 31)) {
      throw IoError("cannot read EXR file '" + path + "': unsupported data window size " + std::to_string(w) + " x " +
                    std::to_string(h));
    }
    GridGeometry geometry;
    geometry.nx = static_cast<int>(w);
    geometry.ny = static_cast<int>(h);
    if (const auto* a = header.findTypedAttribute<Imf::V2dAttribute>(kOriginAttr)) {
      geometry.origin = {a->value().x, a->value().y};
    }
    if (const auto* a = header.findTypedAttribute<Imf::V2dAttribute>(kCellSizeAttr)) {
      geometry.cellSize = {a->value().x, a->value().y};
    }
    image.geometry = geometry;

    const std::size_t nx = static_cast<std::size_t>(w);
    const std::size_t count = geometry.count();
    std::vector<std::pair<std::string, std::vector<float>>> floatImages;
    std::vector<std::pair<std::string, std::vector<uint32_t>>> uintImages;
    std::size_t nFloat = 0, nUint = 0;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
      (it.channel().type == Imf::UINT ? nUint : nFloat)++;
    }
    floatImages.reserve(nFloat);
    uintImages.reserve(nUint);

    Imf::FrameBuffer frame;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
      const Imf::Channel& ch = it.channel();
      if (ch.xSampling != 1 || ch.ySampling != 1) {
        throw IoError("cannot read EXR file '" + path + "': channel '" + it.name() + "' is subsampled");
      }
      if (ch.type == Imf::UINT) {
        uintImages.emplace_back(it.name(), std::vector<uint32_t>(count));
        frame.insert(it.name(),
                     Imf::Slice::Make(Imf::UINT, uintImages.back().second.data(), dw, sizeof(uint32_t), sizeof(uint32_t) * nx));
      } else {
        floatImages.emplace_back(it.name(), std::vector<float>(count));
        frame.insert(it.name(),
                     Imf::Slice::Make(Imf::FLOAT, floatImages.back().second.data(), dw, sizeof(float), sizeof(float) * nx));
      }
    }
    file.setFrameBuffer(frame);
    file.readPixels(dw.min.y, dw.max.y);

    for (auto& [name, img] : floatImages) {
      Grid<float> g(geometry);
      fromNorthUp(img, g);
      image.floats.emplace(name, std::move(g));
    }
    for (auto& [name, img] : uintImages) {
      Grid<uint32_t> g(geometry);
      fromNorthUp(img, g);
      image.uints.emplace(name, std::move(g));
    }
  } catch (const IoError&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError("cannot read EXR file '" + path + "': " + e.what());
  }
  return image;
}

}  // namespace Atoll::io
