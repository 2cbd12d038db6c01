#pragma once
// A coloured triangle mesh (ground-truth surfaces, extracted map surfaces) and PLY I/O.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "viso/map/colourise.h"

namespace viso::map {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;  // m, in the mesh's frame (world for map and GT)
  std::vector<Rgb> colours;               // one per vertex, or empty
  std::vector<std::array<int, 3>> faces;  // vertex indices
};

// Reads a PLY mesh: ascii or binary_little_endian, element vertex with x y z and optional
// red green blue (any scalar types, other properties skipped), element face with a list property
// vertex_indices (or vertex_index); polygons are fanned into triangles; other elements skipped.
// Throws InputError naming the file (and line for ascii) on malformed input or bad indices.
TriangleMesh read_ply_mesh(const std::string& path);

// Binary little-endian PLY: vertex x y z (float) red green blue (uchar) and, for a mesh,
// face vertex_indices (list uchar int). Throws std::runtime_error when the file cannot be written.
void write_ply_mesh(const std::string& path, const TriangleMesh& mesh);
void write_ply_points(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                      const std::vector<Rgb>& colours);

}  // namespace viso::map
