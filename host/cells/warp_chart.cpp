// One chart in one frame: visibility per texel and its bicubic sample.
#include <algorithm>
#include <cmath>

#include "host/cells/cell_builder.h"
#include "host/cells/image_sample.h"
#include "host/cells/cell_row.h"
#include "host/cells/frame_view.h"

namespace er {

int WarpChart(const TriMesh& mesh, const RayCaster& caster, const Chart& chart, const CellFrame& frame,
              const RgbImage& image, std::vector<float>& row, std::vector<std::uint8_t>& known,
              const std::vector<float>* coverage) {
  const FrameView view(frame);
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
      last_facing = e1.cross(e2).dot(view.C - v0) > 0;  // faces are CCW from outside
    }
    if (!last_facing) continue;
    ++facing_any;
    const Eigen::Vector3f P = v0 + tx.b1 * e1 + tx.b2 * e2;
    float x, y;
    if (!view.Sees(caster, P, x, y)) continue;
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
