#pragma once
/// @file Ply.h
/// @brief Binary little-endian PLY meshes with per-vertex attributes.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace Atoll::io {

/// @brief A triangle or quad mesh with named per-vertex attributes, as stored in a PLY file.
struct PlyMesh {
  std::vector<float> positions;       ///< x, y, z per vertex [m]
  std::vector<uint32_t> faceIndices;  ///< verticesPerFace vertex indices per face
  int verticesPerFace = 3;            ///< 3 (triangles) or 4 (quads)
  /// @brief Per-vertex float properties (one value per vertex), written as PLY `float`.
  std::vector<std::pair<std::string, std::vector<float>>> floatProperties;
  /// @brief Per-vertex 8-bit properties (one value per vertex), written as PLY `uchar`.
  std::vector<std::pair<std::string, std::vector<uint8_t>>> ucharProperties;
  /// @brief Per-vertex 32-bit unsigned properties (one value per vertex), written as PLY `uint`.
  std::vector<std::pair<std::string, std::vector<uint32_t>>> uintProperties;
};

/// @brief Writes a binary little-endian PLY file: element `vertex` with x, y, z, then the
/// float, uchar and uint properties in order; element `face` with `list uchar uint
/// vertex_indices`.
/// @throws InputError if positions is not a multiple of 3 or has non-finite values,
///         verticesPerFace is not 3 or 4, an index is out of range, a property has the wrong
///         length, or a property name is empty, contains white space, or repeats.
/// @throws IoError if the file cannot be written or the write is short (the path is a
///         directory, the disk is full, EFBIG; message names the path and the reason). The
///         file is written in place (callers wanting atomic replacement rename a temporary).
void writePly(const std::string& path, const PlyMesh& mesh);

/// @brief Reads a binary little-endian PLY file with the layout writePly writes (vertex
/// properties of type float/uchar/uint, faces of one constant size 3 or 4).
/// @throws IoError if the file cannot be opened, is truncated or uses another layout.
PlyMesh readPly(const std::string& path);

}  // namespace Atoll::io
