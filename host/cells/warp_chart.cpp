// One chart in one frame: visibility per texel and its bicubic sample.
#include <algorithm>
#include <cmath>

#include "host/cells/cell_builder.h"
#include "host/cells/image_sample.h"
#include "host/cells/cell_row.h"

namespace er {

int WarpChart(const TriMesh& mesh, const RayCaster& caster, const Chart& chart, const CellFrame& frame,
              const RgbImage& image, std::vector<float>& row, std::vector<std::uint8_t>& known,
              const std::vector<float>* coverage) {
  const Eigen::Matrix3f R = frame.cam_from_world.linear().cast<float>();
  const Eigen::Vector3f t = frame.cam_from_world.translation().cast<float>();
  const Eigen::Vector3f C = frame.cam_from_world.inverse().translation().cast<float>();
  const Intrinsics& K = frame.intrinsics;
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float W = static_cast<float>(K.width), H = static_cast<float>(K.height);
  if (coverage && coverage->size() != static_cast<std::size_t>(image.width) * image.height)
    throw Error("WarpChart: coverage mask of the wrong size");
  const int N = static_cast<int>(chart.texels.size()), B = chart.blocks, D = chart.dims();
  row.assign(D, 0.0f);
  known.assign(D, 0);
  std::vector<float> count(B, 0.0f);
  int visible = 0, facing_any = 0;
  std::int32_t last_face = -1;
  bool last_facing = false;
  Eigen::Vector3f v0, e1, e2;
  for (int i = 0; i < N; ++i) {
    const ChartTexel& tx = chart.texels[i];
    if (tx.face != last_face) {
      const Eigen::Vector3i& f = mesh.faces[tx.face];
      v0 = mesh.vertices[f[0]];
      e1 = mesh.vertices[f[1]] - v0;
      e2 = mesh.vertices[f[2]] - v0;
      last_face = tx.face;
      last_facing = e1.cross(e2).dot(C - v0) > 0;  // faces are CCW from outside
    }
    if (!last_facing) continue;
    ++facing_any;
    const Eigen::Vector3f P = v0 + tx.b1 * e1 + tx.b2 * e2;
    const Eigen::Vector3f pc = R * P + t;
    if (pc.z() <= 1e-6f) continue;
    const float x = fx * pc.x() / pc.z() + cx, y = fy * pc.y() / pc.z() + cy;
    if (x < 0 || y < 0 || x > W || y > H) continue;
    Eigen::Vector3f d = P - C;
    const float dist = d.norm();
    d /= dist;
    if (caster.Occluded(C, d, 0.0f, dist * (1.0f - 1e-4f))) continue;
    float rgb[3];
    SampleCubicCovered(image, coverage, x, y, rgb);
    AddTexel(row, known, count.data(), N, B, i, chart.block_of_texel[i], rgb);
    ++visible;
  }
  if (facing_any == 0) return -1;
  FinishChroma(row, known, count.data(), N, B);
  return visible;
}

}  // namespace er
