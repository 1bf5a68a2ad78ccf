// Colour images: supersampled primary rays through the lens, Blinn-Phong shading with shadow
// rays to every light that is on, the sheets of the lasers that are on (hal/sim/laser_sheet.h),
// on the object and on the table top, then exposure, white balance, sRGB encoding and Gaussian
// sensor noise on the 8-bit scale.
#ifdef ER_HAVE_EMBREE
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "hal/sim/laser_sheet.h"
#include "hal/sim/renderer.h"

namespace er::hal::sim {

void ParallelRows(int rows, const std::function<void(int)>& fn) {
  const int threads = static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
  std::atomic<int> next{0};
  auto work = [&] {
    for (int r = next++; r < rows; r = next++) fn(r);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
}

double CellRng::Gaussian() {  // Box-Muller
  const double u1 = Uniform(), u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

namespace {

using V3 = Eigen::Vector3f;

struct LitLight {
  V3 position;      // world frame, at this table angle
  float intensity;  // already scaled so the falloff is 1 at the table centre
  float ref_dist2;
};

// Offsets shadow-ray origins off the surface: well above float noise at the object's scale.
constexpr float kSurfaceEps = 2e-5f;

// What the lights and lasers of one frame are, placed in the world frame.
struct Lighting {
  std::vector<LitLight> lights;
  std::vector<LitLaser> lasers;
};

V3 Shade(const SceneView& view, const Lighting& lighting, const V3& org, const V3& dir,
         const er::RayHit& hit) {
  const TriMesh& mesh = view.mesh;
  const Eigen::Vector3i& tri = mesh.faces[hit.face];
  const V3 p = org + hit.t * dir;
  const float b0 = 1 - hit.b1 - hit.b2;
  V3 n = (b0 * mesh.normals[tri[0]] + hit.b1 * mesh.normals[tri[1]] + hit.b2 * mesh.normals[tri[2]]).normalized();
  V3 ng = view.face_normals[hit.face];
  if (ng.dot(dir) > 0) {  // seen from behind (open meshes): light the side we see
    ng = -ng;
    n = -n;
  }
  const V3 albedo = view.texture.AlbedoAt(hit.face, hit.b1, hit.b2, p);
  V3 c = albedo * static_cast<float>(view.shading.ambient);
  const V3 shadow_org = p + kSurfaceEps * ng;
  if (!lighting.lasers.empty()) c += LaserLight(&view.caster, lighting.lasers, p, n, ng, albedo, kSurfaceEps);
  for (const LitLight& l : lighting.lights) {
    V3 to = l.position - p;
    const float d2 = to.squaredNorm();
    const float d = std::sqrt(d2);
    to /= d;
    const float ndl = n.dot(to);
    if (ndl <= 0 || ng.dot(to) <= 0) continue;
    if (view.caster.Occluded(shadow_org, to, 0, d)) continue;
    const float e = l.intensity * l.ref_dist2 / d2;
    const V3 h = (to - dir).normalized();
    const float spec = std::pow(std::max(0.0f, n.dot(h)), static_cast<float>(view.shading.shininess));
    c += albedo * (e * ndl) + V3::Constant(static_cast<float>(view.shading.specular) * e * spec);
  }
  return c;
}

// The distance along the ray to the table top; infinity when the ray misses it.
float TableHit(const TableTop& table, const V3& org, const V3& dir) {
  const float inf = std::numeric_limits<float>::infinity();
  if (table.radius_m <= 0 || dir.z() >= 0 || org.z() <= 0) return inf;
  const float t = -org.z() / dir.z();
  const V3 p = org + t * dir;
  return p.head<2>().squaredNorm() <= static_cast<float>(table.radius_m * table.radius_m) ? t : inf;
}

// The matte table top at p: the lasers always, the lights and ambient only when it is lit.
// `caster` null: the object is off the table and shadows nothing.
V3 ShadeTable(const SceneView& view, const Lighting& lighting, const V3& p, const er::RayCaster* caster) {
  const V3 up = V3::UnitZ();
  const V3 albedo = V3::Constant(static_cast<float>(view.table.albedo));
  V3 c = LaserLight(caster, lighting.lasers, p, up, up, albedo, kSurfaceEps);
  if (!view.table.lit) return c;
  c += albedo * static_cast<float>(view.shading.ambient);
  for (const LitLight& l : lighting.lights) {
    V3 to = l.position - p;
    const float d2 = to.squaredNorm();
    const float d = std::sqrt(d2);
    to /= d;
    if (to.z() <= 0 || (caster && caster->Occluded(p + kSurfaceEps * up, to, 0, d))) continue;
    c += albedo * (l.intensity * l.ref_dist2 / d2 * to.z());
  }
  return c;
}

// The calibration board standing on the table (the object is off it then).
struct PlacedBoard {
  const BoardTexture* texture = nullptr;  // null: no board
  Eigen::Matrix3f board_from_world_r;
  V3 board_from_world_t;
  V3 front;                               // the pattern's normal (world), -board z

  // Distance along the ray to the board and the board-frame point hit; infinity when missed.
  float Hit(const V3& org, const V3& dir, Eigen::Vector2d& xy) const {
    const float inf = std::numeric_limits<float>::infinity();
    if (!texture) return inf;
    const V3 o = board_from_world_r * org + board_from_world_t, d = board_from_world_r * dir;
    if (std::fabs(d.z()) < 1e-9f) return inf;
    const float t = -o.z() / d.z();
    if (t <= 0) return inf;
    xy = (o + t * d).head<2>().cast<double>();
    return texture->AlbedoAt(xy.x(), xy.y()) >= 0 ? t : inf;
  }
};

PlacedBoard PlaceBoard(const SceneView& view, int tilt) {
  PlacedBoard b;
  if (!view.board || tilt < 0 || view.board->board().tilts_deg.empty()) return b;
  const std::vector<double>& tilts = view.board->board().tilts_deg;
  const Pose3 board_from_world = WorldFromBoard(view.board->board(), tilts[tilt % tilts.size()]).inverse();
  b.texture = view.board;
  b.board_from_world_r = board_from_world.linear().cast<float>();
  b.board_from_world_t = board_from_world.translation().cast<float>();
  b.front = -b.board_from_world_r.row(2).transpose();
  return b;
}

// The board's matte print: lights and ambient on its front, a plain grey back.
V3 ShadeBoard(const SceneView& view, const Lighting& lighting, const PlacedBoard& board, const V3& p,
              const V3& dir, const Eigen::Vector2d& xy) {
  const bool front = board.front.dot(dir) < 0;
  const V3 n = front ? board.front : V3(-board.front);
  const V3 albedo = V3::Constant(front ? board.texture->AlbedoAt(xy.x(), xy.y()) : 0.3f);
  V3 c = albedo * static_cast<float>(view.shading.ambient);
  c += LaserLight(nullptr, lighting.lasers, p, n, n, albedo, kSurfaceEps);
  for (const LitLight& l : lighting.lights) {
    V3 to = l.position - p;
    const float d2 = to.squaredNorm();
    to /= std::sqrt(d2);
    const float ndl = n.dot(to);
    if (ndl > 0) c += albedo * (l.intensity * l.ref_dist2 / d2 * ndl);
  }
  return c;
}

// A white card's linear radiance: bright, below clipping at the nominal exposure.
constexpr float kWhiteCardLevel = 0.55f;

// The lens's relative illumination (sim.photometry's vignetting) in common/photometry.h's terms,
// centred on the true principal point.
Photometry TrueVignetting(const SimConfig::CameraPhotometry& ph, const Intrinsics& k) {
  Photometry p;
  if (ph.vignetting.size() != 3) return p;
  p.width = k.width;
  p.height = k.height;
  p.vignetting = {ph.vignetting[0], ph.vignetting[1], ph.vignetting[2]};
  p.vignetting_centre_px = {k.cx, k.cy};
  return p;
}

}  // namespace

std::vector<std::uint8_t> RenderColourImage(const SceneView& view, const RenderRequest& req) {
  const Intrinsics& k = req.intrinsics;
  std::vector<std::uint8_t> img(static_cast<std::size_t>(k.width) * k.height * 3, 0);
  const Pose3 world_from_cam = req.cam_from_world.inverse();
  const Eigen::Matrix3f r_wc = world_from_cam.linear().cast<float>();
  const V3 org = world_from_cam.translation().cast<float>();
  const Pose3 world_from_table = req.table_from_world.inverse();

  Lighting lighting;
  for (const SceneLight& l : view.lights)
    if (std::find(req.lights_on.begin(), req.lights_on.end(), l.id) != req.lights_on.end())
      lighting.lights.push_back({(world_from_table * l.position_table).cast<float>(),
                                 static_cast<float>(l.intensity),
                                 static_cast<float>(l.position_table.squaredNorm())});
  lighting.lasers = PlaceLasers(req.lasers_on, world_from_table);
  const PlacedBoard board = PlaceBoard(view, req.setup == Subject::kBoard ? req.board_tilt : -1);
  const bool object_on_table = req.setup == Subject::kNone;
  // The white card: a matte white sheet lit evenly by the lights that are on, filling the view.
  const V3 card = V3::Constant(req.lights_on.empty() ? 0.0f : kWhiteCardLevel);

  const int ss = std::max(1, req.supersample);
  const float inv_samples = 1.0f / static_cast<float>(ss * ss);
  V3 gain(static_cast<float>(req.white_balance[0]), static_cast<float>(req.white_balance[1]),
          static_cast<float>(req.white_balance[2]));
  gain *= static_cast<float>(req.exposure_scale);
  const SimConfig::CameraPhotometry& ph = req.photometry;
  const Photometry vignetting = TrueVignetting(ph, k);
  for (int ch = 0; ch < 3 && ch < static_cast<int>(ph.colour_gains.size()); ++ch)
    gain[ch] *= static_cast<float>(ph.colour_gains[ch]);
  const float inf = std::numeric_limits<float>::infinity();

  ParallelRows(k.height, [&](int y) {
    for (int x = 0; x < k.width; ++x) {
      V3 sum = V3::Zero();
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          if (req.setup == Subject::kWhiteCard) {
            sum += card;
            continue;
          }
          const double u = x + (sx + 0.5) / ss, v = y + (sy + 0.5) / ss;
          const V3 dir = (r_wc * k.Unproject(u, v).cast<float>()).normalized();
          const float t_table = TableHit(view.table, org, dir);
          if (object_on_table) {
            const er::RayHit hit = view.caster.Intersect(org, dir, 0, inf);
            if (hit.hit && hit.t <= t_table) sum += Shade(view, lighting, org, dir, hit);
            else if (t_table < inf) sum += ShadeTable(view, lighting, org + t_table * dir, &view.caster);
            continue;
          }
          Eigen::Vector2d xy;
          const float t_board = board.Hit(org, dir, xy);
          if (t_board < t_table) sum += ShadeBoard(view, lighting, board, org + t_board * dir, dir, xy);
          else if (t_table < inf) sum += ShadeTable(view, lighting, org + t_table * dir, nullptr);
        }
      const std::size_t pix = static_cast<std::size_t>(y) * k.width + x;
      const V3 linear = (sum * inv_samples).cwiseProduct(gain) * static_cast<float>(vignetting.Vignetting(x + 0.5, y + 0.5));
      CellRng rng(req.noise_seed, pix);
      for (int ch = 0; ch < 3; ++ch) {
        double value = 255.0 * ph.Encode(linear[ch]);
        if (req.noise_sigma > 0) value += req.noise_sigma * rng.Gaussian();
        img[pix * 3 + ch] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0l, 255l));
      }
    }
  });
  return img;
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
