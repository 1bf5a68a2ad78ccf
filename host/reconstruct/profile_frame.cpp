#include "host/reconstruct/profile_frame.h"

#include "common/mesh.h"

namespace er {

std::vector<std::uint8_t> ProfileFrameBytes(const LaserProfile& p) {
  TriMesh m;
  for (const auto& x : p.points_cam) m.vertices.push_back(x.cast<float>());
  m.reflectance = p.intensity;
  return MeshPlyBytes(m);
}

LaserProfile ReadProfileFrame(const Dataset& d, const FrameTag& t) {
  const std::string path = d.PathOf(t);
  TriMesh m;
  ThrowIfError(ReadMeshPly(path, m));
  if (!m.faces.empty()) throw Error(path + ": a profile is a point cloud, this file has faces");
  if (t.light_id < 0)
    throw Error(path + ": the tag's light_id (the laser that drew the profile) is " +
                    std::to_string(t.light_id),
                Code::kInvalidArgument);
  LaserProfile p;
  p.angle_deg = t.measured_angle_deg;
  p.laser = t.light_id;
  p.points_cam.reserve(m.vertices.size());
  for (const auto& v : m.vertices) p.points_cam.push_back(v.cast<double>());
  if (m.reflectance.size() == m.vertices.size()) p.intensity = std::move(m.reflectance);
  return p;
}

}  // namespace er
