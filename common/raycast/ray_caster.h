#pragma once
// Ray casting against a triangle mesh through Embree 3, shared by the simulated devices (rendering,
// range sampling) and the host stages (visibility, cells, synthesis, alignment). Thread-safe after
// Create(); one instance per mesh.
#include <memory>

#include <Eigen/Core>

#include "common/mesh.h"
#include "common/status.h"

namespace er {

struct RayHit {
  bool hit = false;
  float t = 0;        // distance along the (unit) direction
  int face = -1;
  float b1 = 0, b2 = 0;  // barycentrics of the face's second and third vertex
};

class RayCaster {
 public:
  static Status Create(const TriMesh& mesh, std::unique_ptr<RayCaster>& out);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Thread-safe; `dir` must be unit length.
  RayHit Intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;
  bool Occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;

 private:
  struct Impl;
  explicit RayCaster(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace er
