#include "host/synth/view_reproject.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "host/cells/parallel.h"

namespace er {
namespace {

void Bilinear(const RgbImage& img, double u, double v, float out[3]) {
  // Pixel centres at integer + 0.5.
  const double x = std::clamp(u - 0.5, 0.0, img.width - 1.0), y = std::clamp(v - 0.5, 0.0, img.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  for (int c = 0; c < 3; ++c)
    out[c] = (1 - fy) * ((1 - fx) * img.At(x0, y0)[c] + fx * img.At(x1, y0)[c]) +
             fy * ((1 - fx) * img.At(x0, y1)[c] + fx * img.At(x1, y1)[c]);
}

struct Camera {
  const SourceView* view;
  Eigen::Vector3d centre;
};

// Colour of world point X (face normal n) in camera c, or false when c does not see it.
bool Sample(const RayCaster& caster, const Camera& c, const Eigen::Vector3d& X, const Eigen::Vector3d& n,
            float rgb[3]) {
  const Eigen::Vector3d to_cam = c.centre - X;
  if (n.dot(to_cam) <= 0) return false;
  const Eigen::Vector3d p = c.view->cam_from_world * X;
  if (p.z() <= 1e-9) return false;
  const Eigen::Vector2d uv = c.view->intrinsics.Project(p);
  if (uv.x() < 0 || uv.y() < 0 || uv.x() >= c.view->image->width || uv.y() >= c.view->image->height) return false;
  const double dist = to_cam.norm();
  const Eigen::Vector3f dir = (-to_cam / dist).cast<float>();
  if (caster.Occluded(c.centre.cast<float>(), dir, 0.0f, static_cast<float>(dist * (1 - 1e-4)))) return false;
  Bilinear(*c.view->image, uv.x(), uv.y(), rgb);
  return true;
}

}  // namespace

SynthImage ReprojectViews(const TriMesh& mesh, const RayCaster& caster, const Pose3& cam_from_world,
                          const Intrinsics& K, const std::vector<SourceView>& sources,
                          const ReprojectOptions& options) {
  for (const SourceView& s : sources)
    if (!s.image || s.image->width != s.intrinsics.width || s.image->height != s.intrinsics.height)
      throw Error("reprojection: a source view without an image of its intrinsics' size");
  std::vector<Camera> cams;
  for (const SourceView& s : sources) cams.push_back({&s, s.cam_from_world.inverse().translation()});
  const int W = K.width, H = K.height;
  SynthImage out;
  out.rgb.width = W;
  out.rgb.height = H;
  out.rgb.data.assign(static_cast<std::size_t>(W) * H * 3, 0);
  out.alpha.assign(static_cast<std::size_t>(W) * H, 0);
  out.source.assign(static_cast<std::size_t>(W) * H, kPixelBackground);
  const Eigen::Matrix3d world_from_cam = cam_from_world.linear().transpose();
  const Eigen::Vector3d C = cam_from_world.inverse().translation();
  const int blend = std::clamp(options.blend, 1, static_cast<int>(std::max<std::size_t>(1, cams.size())));
  ParallelFor(static_cast<std::size_t>(H), options.threads, 4, [&](std::size_t y, int) {
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d d = (world_from_cam * K.Unproject(x + 0.5, static_cast<double>(y) + 0.5)).normalized();
      const RayHit h = caster.Intersect(C.cast<float>(), d.cast<float>(), 0.0f, std::numeric_limits<float>::infinity());
      if (!h.hit) continue;
      const std::size_t p = y * W + x;
      out.alpha[p] = 255;
      const Eigen::Vector3i& f = mesh.faces[h.face];
      const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                            c = mesh.vertices[f[2]].cast<double>();
      const Eigen::Vector3d n = (b - a).cross(c - a);
      // The hit point from the barycentrics (on the surface, not along a float ray).
      const Eigen::Vector3d X = (1.0 - h.b1 - h.b2) * a + h.b1 * b + h.b2 * c;
      float acc[3] = {0, 0, 0}, rgb[3];
      double wsum = 0;
      for (int i = 0; i < blend; ++i)
        if (Sample(caster, cams[i], X, n, rgb)) {
          for (int ch = 0; ch < 3; ++ch) acc[ch] += static_cast<float>(cams[i].view->weight) * rgb[ch];
          wsum += cams[i].view->weight;
        }
      std::uint8_t src = kPixelOwnRow;
      if (wsum <= 0) {
        src = kPixelNoCell;
        for (std::size_t i = blend; i < cams.size(); ++i)
          if (Sample(caster, cams[i], X, n, acc)) {
            wsum = 1, src = kPixelApproxRow;
            break;
          }
      }
      out.source[p] = src;
      if (wsum <= 0) continue;
      for (int ch = 0; ch < 3; ++ch)
        out.rgb.At(x, static_cast<int>(y))[ch] =
            static_cast<std::uint8_t>(std::clamp(std::lround(acc[ch] / wsum), 0L, 255L));
    }
  });
  return out;
}

}  // namespace er
