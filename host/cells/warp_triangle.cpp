// One triangle in one frame: visibility per texel and the warp into the normalised cell.
#include <algorithm>
#include <cmath>

#include "host/cells/cell_builder.h"
#include "host/cells/image_sample.h"
#include "host/cells/cell_row.h"
#include "host/cells/frame_view.h"

namespace er {

int WarpTriangle(const TriMesh& mesh, const RayCaster& caster, int face, const CellLayout& layout,
                 const CellFrame& frame, const RgbImage& image, std::vector<float>& row,
                 std::vector<std::uint8_t>& known, const std::vector<float>* coverage) {
  const Eigen::Vector3i& f = mesh.faces[face];
  const Eigen::Vector3f v0 = mesh.vertices[f[0]], v1 = mesh.vertices[f[1]], v2 = mesh.vertices[f[2]];
  const FrameView view(frame);
  const Eigen::Vector3f e1 = v1 - v0, e2 = v2 - v0;
  if (e1.cross(e2).dot(view.C - v0) <= 0) return -1;  // back-facing (faces are CCW from outside)

  Eigen::Vector2f px[3];
  const Eigen::Vector3f* vs[3] = {&v0, &v1, &v2};
  float xmin = 1e30f, xmax = -1e30f, ymin = 1e30f, ymax = -1e30f;
  for (int a = 0; a < 3; ++a) {
    if (!view.Project(*vs[a], px[a].x(), px[a].y())) return -1;
    xmin = std::min(xmin, px[a].x()), xmax = std::max(xmax, px[a].x());
    ymin = std::min(ymin, px[a].y()), ymax = std::max(ymax, px[a].y());
  }
  if (xmax < 0 || ymax < 0 || xmin > view.W || ymin > view.H) return -1;
  const float edge = std::max({(px[1] - px[0]).norm(), (px[2] - px[1]).norm(), (px[0] - px[2]).norm()});

  const int S = layout.S, N = layout.texels(), B = layout.blocks(), D = layout.dims();
  const float Sf = static_cast<float>(S);
  // Box filter when a texel step spans more than a pixel.
  const int n = std::clamp(static_cast<int>(std::ceil(edge / Sf - 0.01f)), 1, 4);
  row.assign(D, 0.0f);
  known.assign(D, 0);
  float chroma_count[2048];
  std::vector<float> count_big;
  float* cnt = chroma_count;
  if (B > 2048) {
    count_big.assign(B, 0.0f);
    cnt = count_big.data();
  } else {
    std::fill(cnt, cnt + B, 0.0f);
  }

  if (coverage && coverage->size() != static_cast<std::size_t>(image.width) * image.height)
    throw Error("WarpTriangle: coverage mask of the wrong size");
  auto sample = [&](float x, float y, float out[3]) {
    if (coverage)
      SampleBilinearCovered(image, *coverage, x, y, out);
    else
      SampleBilinear(image, x, y, out);
  };
  // A sub-sample of a texel that was seen, so in front of the camera but for a degenerate pose.
  auto project = [&](float b1, float b2, float& x, float& y) {
    if (!view.Project(v0 + b1 * e1 + b2 * e2, x, y)) x = y = -1.0f;
  };

  int visible = 0;
  for (int i = 0; i < S; ++i) {
    for (int j = 0; j < S - i; ++j) {
      const float b1 = (static_cast<float>(i) + 1.0f / 3.0f) / Sf, b2 = (static_cast<float>(j) + 1.0f / 3.0f) / Sf;
      float x, y;
      if (!view.Sees(caster, v0 + b1 * e1 + b2 * e2, x, y)) continue;
      float rgb[3];
      if (n == 1) {
        sample(x, y, rgb);
      } else {
        rgb[0] = rgb[1] = rgb[2] = 0;
        for (int qa = 0; qa < n; ++qa) {
          for (int qb = 0; qb < n; ++qb) {
            float sb1 = (static_cast<float>(i) + 1.0f / 3.0f + (qa + 0.5f) / n - 0.5f) / Sf;
            float sb2 = (static_cast<float>(j) + 1.0f / 3.0f + (qb + 0.5f) / n - 0.5f) / Sf;
            sb1 = std::max(sb1, 0.0f), sb2 = std::max(sb2, 0.0f);
            if (sb1 + sb2 > 1.0f) {
              const float s = 1.0f / (sb1 + sb2);
              sb1 *= s, sb2 *= s;
            }
            float sx, sy, c[3];
            project(sb1, sb2, sx, sy);
            sample(sx, sy, c);
            for (int k = 0; k < 3; ++k) rgb[k] += c[k];
          }
        }
        for (int k = 0; k < 3; ++k) rgb[k] /= static_cast<float>(n * n);
      }
      AddTexel(row, known, cnt, N, B, CellLayout::Index(i, j, S), layout.BlockOf(i, j), rgb);
      ++visible;
    }
  }
  FinishChroma(row, known, cnt, N, B);
  return visible;
}

}  // namespace er
