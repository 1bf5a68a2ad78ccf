// Embree 3: one static triangle geometry, built once (medium quality: a fast build, and tracing is as fast).
#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <string>

#include "common/raycast/ray_caster.h"

namespace er {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RayCaster::~RayCaster() = default;

Status RayCaster::Create(const TriMesh& mesh, std::unique_ptr<RayCaster>& out) {
  if (mesh.faces.empty()) return {Code::kInvalidArgument, "ray caster: the mesh has no faces"};
  auto impl = std::make_unique<Impl>();
  impl->device = rtcNewDevice(nullptr);
  if (!impl->device)
    return {Code::kUnsupported, "ray caster: Embree device: error " + std::to_string(rtcGetDeviceError(nullptr))};
  RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.faces.size()));
  if (!vb || !ib) {
    rtcReleaseGeometry(geom);
    return {Code::kIo, "ray caster: Embree could not allocate the mesh buffers"};
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int a = 0; a < 3; ++a) vb[3 * i + a] = mesh.vertices[i][a];
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    for (int a = 0; a < 3; ++a) ib[3 * i + a] = static_cast<unsigned>(mesh.faces[i][a]);
  rtcCommitGeometry(geom);
  impl->scene = rtcNewScene(impl->device);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_MEDIUM);
  rtcAttachGeometry(impl->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl->scene);
  const RTCError err = rtcGetDeviceError(impl->device);
  if (err != RTC_ERROR_NONE) return {Code::kIo, "ray caster: Embree build failed: error " + std::to_string(err)};
  out.reset(new RayCaster(std::move(impl)));
  return Status::Ok();
}

namespace {

void FillRay(RTCRay& ray, const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) {
  ray.org_x = org.x();
  ray.org_y = org.y();
  ray.org_z = org.z();
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0;
  ray.mask = 0xffffffffu;
  ray.id = 0;
  ray.flags = 0;
}

}  // namespace

RayHit RayCaster::Intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                            float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  FillRay(rh.ray, org, dir, tnear, tfar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.t = rh.ray.tfar;
  out.face = static_cast<int>(rh.hit.primID);
  out.b1 = rh.hit.u;
  out.b2 = rh.hit.v;
  return out;
}

bool RayCaster::Occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  FillRay(ray, org, dir, tnear, tfar);
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

}  // namespace er
