#pragma once
// Wavefront OBJ geometry as a TriMesh: "v x y z" vertices (an optional w or r g b is ignored),
// "f" faces (v, v/t, v//n, v/t/n; negative indices count from the end; polygons become fans),
// "vn" normals used only for a point cloud with one per vertex. Materials, texture
// coordinates, groups and other keywords are skipped.
// Hand-written rather than tinyobjloader: tinyobjloader reads a non-numeric coordinate as 0
// without a word, and an import must name the file and line of every bad value.
#include <string>

#include "common/mesh.h"
#include "common/status.h"

namespace er {

// Errors name the file and line ("a.obj: line 7: ...").
Status ParseObj(const std::string& text, const std::string& name, TriMesh& out);
Status ReadObj(const std::string& path, TriMesh& out);

}  // namespace er
