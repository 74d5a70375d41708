/// @file Png.cpp
/// @brief PNG writing with libpng (8-bit RGB previews, 16-bit greyscale maps) and the shaded-relief preview.
#include "atoll/io/Png.h"

#include <png.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <numbers>

#include "atoll/core/Error.h"

namespace Atoll::io {
namespace {

/// Where libpng's error callback leaves its message before jumping back.
struct PngErrorState {
  char message[256] = {0};
};

extern "C" void pngError(png_structp png, png_const_charp msg) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  if (state) std::snprintf(state->message, sizeof(state->message), "%s", msg ? msg : "libpng error");
  png_longjmp(png, 1);
}

extern "C" void pngWarning(png_structp, png_const_charp) {}  // never print

/// The libpng calls, kept in a function whose locals are all trivially destructible so that
/// the longjmp out of an error is well defined. Returns false with state.message on error.
bool encodePng(std::FILE* fp, int width, int height, int bitDepth, int colourType, png_bytep* rows, png_textp text, int textCount,
               PngErrorState& state) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, pngError, pngWarning);
  if (!png) {
    std::snprintf(state.message, sizeof(state.message), "cannot create libpng write struct");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(state.message, sizeof(state.message), "cannot create libpng info struct");
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bitDepth, colourType,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (textCount > 0) png_set_text(png, info, text, textCount);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// Opens `path`, encodes the rows and closes the file, checking every step.
void writePngRows(const std::string& path, int width, int height, int bitDepth, int colourType, png_bytep* rows,
                  png_textp text = nullptr, int textCount = 0) {
  std::FILE* fp = std::fopen(path.c_str(), "wb");
  if (!fp) throw IoError("cannot write PNG file '" + path + "': " + std::strerror(errno));
  PngErrorState state;
  const bool ok = encodePng(fp, width, height, bitDepth, colourType, rows, text, textCount, state);
  int err = 0;
  if (std::fflush(fp) != 0) err = errno;
  if (std::fclose(fp) != 0 && err == 0) err = errno;
  if (!ok) throw IoError("cannot write PNG file '" + path + "': " + state.message);
  if (err != 0) throw IoError("cannot write PNG file '" + path + "': " + std::strerror(err));
}

void requireImageSize(int width, int height, std::size_t given, std::size_t perPixel, const char* what) {
  if (width <= 0) throw InputError("width", "PNG width must be positive, got " + std::to_string(width));
  if (height <= 0) throw InputError("height", "PNG height must be positive, got " + std::to_string(height));
  const std::size_t expected = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * perPixel;
  if (given != expected) {
    throw InputError(what, "expected " + std::to_string(expected) + " values for " + std::to_string(width) + " x " +
                               std::to_string(height) + " pixels, got " + std::to_string(given));
  }
}

uint8_t toByte(double v) {
  const double r = std::round(v);
  return static_cast<uint8_t>(std::clamp(r, 0.0, 255.0));
}

}  // namespace

void writePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
  requireImageSize(width, height, rgb.size(), 3, "rgb");
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    // libpng only reads the rows; the cast drops the const it does not declare.
    rows[static_cast<std::size_t>(y)] =
        const_cast<png_bytep>(rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 3);
  }
  writePngRows(path, width, height, 8, PNG_COLOR_TYPE_RGB, rows.data());
}

void writePng16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& gray,
                const std::vector<std::pair<std::string, std::string>>& text) {
  requireImageSize(width, height, gray.size(), 1, "gray");
  for (const auto& [key, value] : text) {
    const bool printable = std::all_of(key.begin(), key.end(), [](char c) {
      const auto u = static_cast<unsigned char>(c);
      return (u >= 32 && u <= 126) || u >= 161;
    });
    if (key.empty() || key.size() > 79 || !printable || key.front() == ' ' || key.back() == ' ')
      throw InputError("text", "PNG keyword '" + key + "' must be 1 to 79 printable Latin-1 characters");
    if (value.find('\0') != std::string::npos) throw InputError("text", "PNG text of '" + key + "' holds a NUL character");
  }
  // PNG stores 16-bit samples big-endian, whatever the machine's byte order.
  std::vector<png_byte> bytes(gray.size() * 2);
  for (std::size_t k = 0; k < gray.size(); ++k) {
    bytes[2 * k] = static_cast<png_byte>(gray[k] >> 8);
    bytes[2 * k + 1] = static_cast<png_byte>(gray[k] & 0xFF);
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[static_cast<std::size_t>(y)] = bytes.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 2;
  // libpng reads the keys and texts without changing them; its struct does not declare them const.
  std::vector<png_text> chunks(text.size());
  for (std::size_t k = 0; k < text.size(); ++k) {
    chunks[k].compression = PNG_TEXT_COMPRESSION_NONE;
    chunks[k].key = const_cast<png_charp>(text[k].first.c_str());
    chunks[k].text = const_cast<png_charp>(text[k].second.c_str());
    chunks[k].text_length = text[k].second.size();
  }
  writePngRows(path, width, height, 16, PNG_COLOR_TYPE_GRAY, rows.data(), chunks.data(), static_cast<int>(chunks.size()));
}

std::vector<uint8_t> shadedRelief(const Grid<float>& height, const Grid<uint8_t>& regions,
                                  const std::vector<std::array<uint8_t, 3>>& regionColours, double waterLevel) {
  const GridGeometry& g = height.geometry();
  const int nx = g.nx;
  const int ny = g.ny;
  if (nx <= 0 || ny <= 0 || height.size() != g.count()) {
    throw InputError("height", "height grid is empty (" + std::to_string(nx) + " x " + std::to_string(ny) + ")");
  }
  if (regions.nx() != nx || regions.ny() != ny || regions.size() != g.count()) {
    throw InputError("regions", "region grid is " + std::to_string(regions.nx()) + " x " + std::to_string(regions.ny()) +
                                    " but height grid is " + std::to_string(nx) + " x " + std::to_string(ny));
  }
  if (!std::isfinite(waterLevel)) throw InputError("waterLevel", "water level is not finite");
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0 && g.cellSize.y > 0)) {
    throw InputError("height.cellSize", "cell size must be positive and finite, got (" + std::to_string(g.cellSize.x) + ", " +
                                            std::to_string(g.cellSize.y) + ")");
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if (!std::isfinite(height(i, j))) {
        throw InputError("height", "height at (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
      }
      if (regions(i, j) >= regionColours.size()) {
        throw InputError("regions", "region id " + std::to_string(regions(i, j)) + " at (" + std::to_string(i) + ", " +
                                        std::to_string(j) + ") has no colour (" + std::to_string(regionColours.size()) +
                                        " colours given)");
      }
    }
  }

  // Sun from the north-west (-X, +Y) at 45 degrees above the horizon.
  const double elevation = std::numbers::pi / 4.0;
  const double sx = -std::cos(elevation) * std::sqrt(0.5);
  const double sy = std::cos(elevation) * std::sqrt(0.5);
  const double sz = std::sin(elevation);
  const double cx = g.cellSize.x;
  const double cy = g.cellSize.y;
  constexpr double kAmbient = 0.35;  // shade of a slope facing away from the sun
  constexpr double kWater[3] = {28.0, 107.0, 160.0};
  constexpr double kTintDepth = 6.0;   // [m] e-folding depth of the blue tint
  constexpr double kDarkDepth = 40.0;  // [m] e-folding depth of the darkening

  std::vector<uint8_t> rgb(g.count() * 3);
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int row = rows.begin(); row != rows.end(); ++row) {
      const int j = ny - 1 - row;
      const int jm = std::max(j - 1, 0);
      const int jp = std::min(j + 1, ny - 1);
      for (int i = 0; i < nx; ++i) {
        const int im = std::max(i - 1, 0);
        const int ip = std::min(i + 1, nx - 1);
        const double dzdx = ip > im ? (double(height(ip, j)) - height(im, j)) / ((ip - im) * cx) : 0.0;
        const double dzdy = jp > jm ? (double(height(i, jp)) - height(i, jm)) / ((jp - jm) * cy) : 0.0;
        const double len = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
        const double lambert = std::max(0.0, (-dzdx * sx - dzdy * sy + sz) / len);
        const double shade = kAmbient + (1.0 - kAmbient) * lambert / sz;

        const auto& colour = regionColours[regions(i, j)];
        double c[3] = {colour[0] * shade, colour[1] * shade, colour[2] * shade};
        const double depth = waterLevel - height(i, j);
        if (depth > 0.0) {
          const double tint = 0.75 * (1.0 - std::exp(-depth / kTintDepth));
          const double dark = 0.35 + 0.65 * std::exp(-depth / kDarkDepth);
          for (int k = 0; k < 3; ++k) c[k] = (c[k] * (1.0 - tint) + kWater[k] * tint) * dark;
        }
        uint8_t* px = rgb.data() + (static_cast<std::size_t>(row) * nx + i) * 3;
        for (int k = 0; k < 3; ++k) px[k] = toByte(c[k]);
      }
    }
  });
  return rgb;
}

}  // namespace Atoll::io
