#pragma once
// Turns an implicit surface (a signed distance-like field, negative inside) into a closed
// triangle mesh: naive surface nets on a regular grid, then every vertex pulled onto the
// surface, with normals from the field's gradient.
#include <functional>

#include <Eigen/Core>

#include "common/mesh.h"

namespace er::hal::sim {

using Field = std::function<float(const Eigen::Vector3f&)>;

struct PolygoniseOptions {
  Eigen::Vector3f min_corner{-0.1f, -0.1f, -0.1f};  // grid box (metres); the surface inside it
  Eigen::Vector3f max_corner{0.1f, 0.1f, 0.1f};
  float cell = 0.002f;                               // grid spacing (metres)
  int projection_steps = 2;                          // Newton steps pulling vertices onto f = 0
};

// Faces counter-clockwise seen from outside; fills vertices, faces and normals.
TriMesh Polygonise(const Field& field, const PolygoniseOptions& opt);

// The field's unit gradient at p (central differences of step h).
Eigen::Vector3f FieldNormal(const Field& field, const Eigen::Vector3f& p, float h);

}  // namespace er::hal::sim
