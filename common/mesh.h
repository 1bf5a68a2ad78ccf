#pragma once
// A triangle mesh with the per-vertex attributes the method needs: normals, the laser's
// reflectance (0..1), an optional colour and texture coordinates.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"

namespace er {

struct TriMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;      // empty or one per vertex, unit length
  std::vector<float> reflectance;            // empty or one per vertex, 0..1
  std::vector<Eigen::Vector3f> colours;      // empty or one per vertex, linear RGB 0..1
  std::vector<Eigen::Vector2f> uvs;          // empty or one per vertex
  std::vector<Eigen::Vector3i> faces;        // counter-clockwise seen from outside

  // Area-weighted vertex normals from the faces; a vertex on no face gets a zero normal.
  void ComputeNormals();
  // Every index in range, every attribute array empty or of vertex count, every value finite.
  Status Validate(const std::string& name) const;
};

// Binary little-endian PLY: x y z [nx ny nz] [reflectance] [red green blue (uchar)] [s t],
// faces as "vertex_indices" lists.
Status WriteMeshPly(const std::string& path, const TriMesh& mesh);
std::vector<std::uint8_t> MeshPlyBytes(const TriMesh& mesh);
// Reads ASCII and binary PLY meshes (and point clouds: no faces); errors name the file and line
// or element.
Status ReadMeshPly(const std::string& path, TriMesh& out);

}  // namespace er
