/// @file Ply.cpp
/// @brief Binary little-endian PLY writer and the matching minimal reader.
#include "atoll/io/Ply.h"

#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "WriteBytes.h"
#include "atoll/core/Error.h"

namespace Atoll::io {
namespace {

static_assert(std::endian::native == std::endian::little || std::endian::native == std::endian::big,
              "mixed-endian hosts are not supported");

template <class T>
T byteSwap(T v) {
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (std::size_t k = 0; k < sizeof(T) / 2; ++k) std::swap(b[k], b[sizeof(T) - 1 - k]);
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

template <class T>
void put(std::string& out, T v) {
  v = byteSwap(v);
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}

void checkName(const std::string& name, const std::string& field, std::set<std::string>& names) {
  if (name.empty()) throw InputError(field, "property name is empty");
  for (char ch : name) {
    if (std::isspace(static_cast<unsigned char>(ch)) || !std::isprint(static_cast<unsigned char>(ch))) {
      throw InputError(field, "property name '" + name + "' contains white space or a control character");
    }
  }
  if (!names.insert(name).second) throw InputError(field, "duplicate property name '" + name + "'");
}

template <class V>
void checkProperties(const V& props, const std::string& kind, std::size_t vertexCount, std::set<std::string>& names) {
  for (std::size_t k = 0; k < props.size(); ++k) {
    const std::string field = kind + "[" + std::to_string(k) + "]";
    checkName(props[k].first, field, names);
    if (props[k].second.size() != vertexCount) {
      throw InputError(field, "property '" + props[k].first + "' has " + std::to_string(props[k].second.size()) + " values for " +
                                  std::to_string(vertexCount) + " vertices");
    }
  }
}

std::size_t validate(const PlyMesh& m) {
  if (m.positions.size() % 3 != 0) {
    throw InputError("positions", "size " + std::to_string(m.positions.size()) + " is not a multiple of 3");
  }
  const std::size_t vertexCount = m.positions.size() / 3;
  if (vertexCount > std::numeric_limits<uint32_t>::max()) {
    throw InputError("positions", std::to_string(vertexCount) + " vertices exceed 32-bit indices");
  }
  for (std::size_t k = 0; k < m.positions.size(); ++k) {
    if (!std::isfinite(m.positions[k])) {
      throw InputError("positions",
                       "coordinate " + std::to_string(k % 3) + " of vertex " + std::to_string(k / 3) + " is not finite");
    }
  }
  if (m.verticesPerFace != 3 && m.verticesPerFace != 4) {
    throw InputError("verticesPerFace", "must be 3 or 4, got " + std::to_string(m.verticesPerFace));
  }
  if (m.faceIndices.size() % static_cast<std::size_t>(m.verticesPerFace) != 0) {
    throw InputError("faceIndices", "size " + std::to_string(m.faceIndices.size()) + " is not a multiple of " +
                                        std::to_string(m.verticesPerFace));
  }
  for (std::size_t k = 0; k < m.faceIndices.size(); ++k) {
    if (m.faceIndices[k] >= vertexCount) {
      throw InputError("faceIndices", "index " + std::to_string(m.faceIndices[k]) + " at position " + std::to_string(k) +
                                          " is out of range (" + std::to_string(vertexCount) + " vertices)");
    }
  }
  std::set<std::string> names{"x", "y", "z"};
  checkProperties(m.floatProperties, "floatProperties", vertexCount, names);
  checkProperties(m.ucharProperties, "ucharProperties", vertexCount, names);
  checkProperties(m.uintProperties, "uintProperties", vertexCount, names);
  return vertexCount;
}

[[noreturn]] void readFail(const std::string& path, const std::string& why) {
  throw IoError("cannot read PLY file '" + path + "': " + why);
}

enum class PropType { Float, UChar, UInt };

bool parseType(const std::string& t, PropType& out) {
  if (t == "float" || t == "float32")
    out = PropType::Float;
  else if (t == "uchar" || t == "uint8")
    out = PropType::UChar;
  else if (t == "uint" || t == "uint32")
    out = PropType::UInt;
  else
    return false;
  return true;
}

std::size_t typeSize(PropType t) { return t == PropType::UChar ? 1 : 4; }

/// Reads fixed-size little-endian values from an in-memory file with bounds checking.
struct Cursor {
  const std::string& data;
  std::size_t at;
  const std::string& path;
  template <class T>
  T get() {
    if (data.size() - at < sizeof(T)) readFail(path, "file is truncated");
    T v;
    std::memcpy(&v, data.data() + at, sizeof(T));
    at += sizeof(T);
    return byteSwap(v);
  }
};

// The whole file in memory.
std::string readWholeFile(const std::string& path) {
  errno = 0;
  std::ifstream file(path, std::ios::binary);
  if (!file) readFail(path, std::strerror(errno ? errno : ENOENT));
  std::ostringstream ss;
  ss << file.rdbuf();
  if (file.bad()) readFail(path, "read error");
  return ss.str();
}

// What the header declares: the element counts, the vertex properties in file order, where the
// binary body starts.
struct PlyHeader {
  std::size_t vertexCount = 0, faceCount = 0;
  std::vector<std::pair<std::string, PropType>> vertexProps;
  bool sawFormat = false, sawFaceList = false;
  std::size_t bodyStart = 0;
};

// A "property" line of `element`: a vertex property of a supported type, or the face's list of
// vertex indices.
void parseProperty(std::istringstream& words, const std::string& line, const std::string& element, const std::string& path,
                   PlyHeader& h) {
  std::string type;
  words >> type;
  if (element == "vertex") {
    std::string name;
    words >> name;
    PropType t;
    if (!parseType(type, t)) readFail(path, "unsupported vertex property type '" + type + "'");
    h.vertexProps.emplace_back(name, t);
  } else if (element == "face") {
    std::string countType, indexType, name;
    words >> countType >> indexType >> name;
    if (type != "list" || (countType != "uchar" && countType != "uint8") ||
        (indexType != "uint" && indexType != "uint32" && indexType != "int" && indexType != "int32") ||
        (name != "vertex_indices" && name != "vertex_index")) {
      readFail(path, "unsupported face property '" + line + "'");
    }
    h.sawFaceList = true;
  } else {
    readFail(path, "property outside of an element");
  }
}

// The header, from "ply" to "end_header": a binary little-endian format, the vertex and face
// elements, a vertex element that starts with float x, y, z.
PlyHeader parseHeader(const std::string& data, const std::string& path) {
  const std::string endMarker = "end_header\n";
  const std::size_t end = data.find(endMarker);
  if (data.rfind("ply\n", 0) != 0 || end == std::string::npos) readFail(path, "not a PLY file");

  std::istringstream header(data.substr(0, end));
  std::string line;
  PlyHeader h;
  std::string element;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "ply" || keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      std::string fmt, version;
      words >> fmt >> version;
      if (fmt != "binary_little_endian") readFail(path, "unsupported format '" + fmt + "'");
      h.sawFormat = true;
    } else if (keyword == "element") {
      std::size_t count = 0;
      words >> element >> count;
      if (!words) readFail(path, "malformed element line '" + line + "'");
      if (element == "vertex")
        h.vertexCount = count;
      else if (element == "face")
        h.faceCount = count;
      else
        readFail(path, "unsupported element '" + element + "'");
    } else if (keyword == "property") {
      parseProperty(words, line, element, path, h);
    } else {
      readFail(path, "unsupported header line '" + line + "'");
    }
  }
  if (!h.sawFormat) readFail(path, "missing format line");
  if (h.faceCount > 0 && !h.sawFaceList) readFail(path, "faces without vertex_indices");
  const auto& props = h.vertexProps;
  if (props.size() < 3 || props[0] != std::pair<std::string, PropType>{"x", PropType::Float} ||
      props[1] != std::pair<std::string, PropType>{"y", PropType::Float} ||
      props[2] != std::pair<std::string, PropType>{"z", PropType::Float}) {
    readFail(path, "vertex element must start with float x, y, z");
  }
  h.bodyStart = end + endMarker.size();
  return h;
}

// The vertex records: positions and the extra properties, each in the list of its type.
void readVertices(Cursor& cur, const PlyHeader& h, PlyMesh& m) {
  const std::size_t vertexCount = h.vertexCount;
  const auto& vertexProps = h.vertexProps;
  std::size_t vertexBytes = 0;
  for (const auto& p : vertexProps) vertexBytes += typeSize(p.second);
  if (vertexCount > (cur.data.size() - cur.at) / vertexBytes) readFail(cur.path, "file is truncated");

  m.positions.resize(3 * vertexCount);
  std::vector<std::size_t> slot(vertexProps.size(), 0);
  for (std::size_t k = 3; k < vertexProps.size(); ++k) {
    const auto& [name, type] = vertexProps[k];
    switch (type) {
      case PropType::Float:
        slot[k] = m.floatProperties.size();
        m.floatProperties.emplace_back(name, std::vector<float>(vertexCount));
        break;
      case PropType::UChar:
        slot[k] = m.ucharProperties.size();
        m.ucharProperties.emplace_back(name, std::vector<uint8_t>(vertexCount));
        break;
      case PropType::UInt:
        slot[k] = m.uintProperties.size();
        m.uintProperties.emplace_back(name, std::vector<uint32_t>(vertexCount));
        break;
    }
  }
  for (std::size_t v = 0; v < vertexCount; ++v) {
    for (std::size_t k = 0; k < vertexProps.size(); ++k) {
      switch (vertexProps[k].second) {
        case PropType::Float: {
          const float f = cur.get<float>();
          if (k < 3)
            m.positions[3 * v + k] = f;
          else
            m.floatProperties[slot[k]].second[v] = f;
          break;
        }
        case PropType::UChar:
          m.ucharProperties[slot[k]].second[v] = cur.get<uint8_t>();
          break;
        case PropType::UInt:
          m.uintProperties[slot[k]].second[v] = cur.get<uint32_t>();
          break;
      }
    }
  }
}

// The faces: all triangles or all quads (as face 0), every index naming a vertex.
void readFaces(Cursor& cur, const PlyHeader& h, PlyMesh& m) {
  const std::string& path = cur.path;
  m.verticesPerFace = 3;
  if (h.faceCount > (cur.data.size() - cur.at) / 13) readFail(path, "file is truncated");
  m.faceIndices.reserve(h.faceCount * 4);
  for (std::size_t f = 0; f < h.faceCount; ++f) {
    const int n = cur.get<uint8_t>();
    if (f == 0) {
      if (n != 3 && n != 4) readFail(path, "face 0 has " + std::to_string(n) + " vertices (3 or 4 supported)");
      m.verticesPerFace = n;
    } else if (n != m.verticesPerFace) {
      readFail(path, "face " + std::to_string(f) + " has " + std::to_string(n) + " vertices, face 0 has " +
                         std::to_string(m.verticesPerFace));
    }
    for (int k = 0; k < n; ++k) {
      const uint32_t idx = cur.get<uint32_t>();
      if (idx >= h.vertexCount) readFail(path, "face " + std::to_string(f) + " has out-of-range index " + std::to_string(idx));
      m.faceIndices.push_back(idx);
    }
  }
}

}  // namespace

void writePly(const std::string& path, const PlyMesh& m) {
  const std::size_t vertexCount = validate(m);
  const std::size_t faceCount = m.faceIndices.size() / static_cast<std::size_t>(m.verticesPerFace);

  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by atoll\n";
  header << "element vertex " << vertexCount << "\n";
  header << "property float x\nproperty float y\nproperty float z\n";
  for (const auto& p : m.floatProperties) header << "property float " << p.first << "\n";
  for (const auto& p : m.ucharProperties) header << "property uchar " << p.first << "\n";
  for (const auto& p : m.uintProperties) header << "property uint " << p.first << "\n";
  header << "element face " << faceCount << "\n";
  header << "property list uchar uint vertex_indices\nend_header\n";

  std::string out = header.str();
  const std::size_t vertexBytes = 12 + 4 * m.floatProperties.size() + m.ucharProperties.size() + 4 * m.uintProperties.size();
  out.reserve(out.size() + vertexCount * vertexBytes + faceCount * (1 + 4 * m.verticesPerFace));
  for (std::size_t v = 0; v < vertexCount; ++v) {
    put(out, m.positions[3 * v]);
    put(out, m.positions[3 * v + 1]);
    put(out, m.positions[3 * v + 2]);
    for (const auto& p : m.floatProperties) put(out, p.second[v]);
    for (const auto& p : m.ucharProperties) put(out, p.second[v]);
    for (const auto& p : m.uintProperties) put(out, p.second[v]);
  }
  for (std::size_t f = 0; f < faceCount; ++f) {
    put(out, static_cast<uint8_t>(m.verticesPerFace));
    for (int k = 0; k < m.verticesPerFace; ++k) {
      put(out, m.faceIndices[f * static_cast<std::size_t>(m.verticesPerFace) + static_cast<std::size_t>(k)]);
    }
  }

  detail::writeBytes(path, out, "PLY");
}

PlyMesh readPly(const std::string& path) {
  const std::string data = readWholeFile(path);
  const PlyHeader header = parseHeader(data, path);
  PlyMesh m;
  Cursor cur{data, header.bodyStart, path};
  readVertices(cur, header, m);
  readFaces(cur, header, m);
  return m;
}

}  // namespace Atoll::io
