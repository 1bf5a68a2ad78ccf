// bench_decimate MESH.ply N OUT.ply: the mesh decimated to N triangles by Open3D's quadric edge
// collapse, the same call host/reconstruct/surface.cpp makes, so the cell-size sweep of
// scripts/bench-compression runs on meshes like the ones the pipeline produces.
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <open3d/geometry/TriangleMesh.h>

#include "common/mesh.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: bench_decimate MESH.ply TRIANGLES OUT.ply\n");
    return 2;
  }
  er::TriMesh in;
  if (const er::Status st = er::ReadMeshPly(argv[1], in); !st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    return 1;
  }
  open3d::geometry::TriangleMesh m;
  for (const auto& v : in.vertices) m.vertices_.push_back(v.cast<double>());
  m.triangles_.assign(in.faces.begin(), in.faces.end());
  auto dec = m.SimplifyQuadricDecimation(std::atoi(argv[2]), std::numeric_limits<double>::infinity(), 1.0);
  dec->RemoveDegenerateTriangles();
  dec->RemoveUnreferencedVertices();
  dec->ComputeVertexNormals();
  er::TriMesh out;
  for (const auto& v : dec->vertices_) out.vertices.push_back(v.cast<float>());
  for (const auto& n : dec->vertex_normals_) out.normals.push_back(n.cast<float>());
  out.faces.assign(dec->triangles_.begin(), dec->triangles_.end());
  if (const er::Status st = er::WriteMeshPly(argv[3], out); !st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    return 1;
  }
  std::printf("%zu -> %zu triangles\n", in.faces.size(), out.faces.size());
  return 0;
}
