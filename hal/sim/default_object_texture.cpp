// The default object's paint. Hash-based value noise written here (a few lines) rather than a
// noise library: the pattern only has to be varied, deterministic and cheap per ray.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "hal/sim/default_object.h"

namespace er::hal::sim {
namespace {

using V3 = Eigen::Vector3f;

std::uint32_t Hash(int x, int y, int z, std::uint32_t salt) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 73856093u ^ static_cast<std::uint32_t>(y) * 19349663u ^
                    static_cast<std::uint32_t>(z) * 83492791u ^ salt * 2654435761u;
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  h *= 0x297a2d39u;
  h ^= h >> 15;
  return h;
}

float Unit(std::uint32_t h) { return static_cast<float>(h & 0xffffffu) / 16777216.0f; }

float Smooth(float t) { return t * t * (3 - 2 * t); }

float SmoothStep(float a, float b, float x) { return Smooth(std::clamp((x - a) / (b - a), 0.0f, 1.0f)); }

// Trilinear value noise in [0, 1).
float Noise(const V3& p, std::uint32_t salt) {
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int x = static_cast<int>(fx), y = static_cast<int>(fy), z = static_cast<int>(fz);
  const float tx = Smooth(p.x() - fx), ty = Smooth(p.y() - fy), tz = Smooth(p.z() - fz);
  float c[2][2][2];
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) c[k][j][i] = Unit(Hash(x + i, y + j, z + k, salt));
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float y0 = lerp(lerp(c[0][0][0], c[0][0][1], tx), lerp(c[0][1][0], c[0][1][1], tx), ty);
  const float y1 = lerp(lerp(c[1][0][0], c[1][0][1], tx), lerp(c[1][1][0], c[1][1][1], tx), ty);
  return lerp(y0, y1, tz);
}

float Fbm(const V3& p, std::uint32_t salt) {
  return (0.5f * Noise(p, salt) + 0.25f * Noise(2.03f * p, salt + 1) + 0.125f * Noise(4.01f * p, salt + 2)) /
         0.875f;
}

V3 Mix(const V3& a, const V3& b, float t) { return a + (b - a) * t; }

// Round spots, one at most per 18 mm cell, kept inside their cell so only one cell is looked at.
bool Spot(const V3& p, V3& colour) {
  static const std::array<V3, 4> kPalette = {V3(0.08f, 0.20f, 0.65f), V3(0.10f, 0.50f, 0.15f),
                                             V3(0.55f, 0.08f, 0.40f), V3(0.85f, 0.72f, 0.10f)};
  const float size = 0.018f;
  const V3 q = p / size;
  const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y())),
            z = static_cast<int>(std::floor(q.z()));
  const std::uint32_t h = Hash(x, y, z, 99);
  if (Unit(h) > 0.3f) return false;
  const V3 centre(x + 0.35f + 0.3f * Unit(Hash(x, y, z, 100)), y + 0.35f + 0.3f * Unit(Hash(x, y, z, 101)),
                  z + 0.35f + 0.3f * Unit(Hash(x, y, z, 102)));
  if ((q - centre).norm() > 0.33f) return false;
  colour = kPalette[(h >> 24) % kPalette.size()];
  return true;
}

}  // namespace

Eigen::Vector3f DefaultObjectAlbedo(const Eigen::Vector3f& p) {
  const V3 cream(0.80f, 0.74f, 0.62f), orange(0.78f, 0.33f, 0.08f), tabby(0.38f, 0.13f, 0.03f),
      dark(0.08f, 0.06f, 0.05f);
  // Face first: eyes (green iris, black pupil) and a pink nose, on the head's front.
  for (float s : {-1.0f, 1.0f}) {
    const float e = (p - V3(s * 0.0145f, -0.056f, 0.161f)).norm();
    if (e < 0.0035f) return V3(0.02f, 0.02f, 0.02f);
    if (e < 0.0075f) return V3(0.25f, 0.62f, 0.12f);
  }
  if ((p - V3(0, -0.067f, 0.149f)).norm() < 0.0055f) return V3(0.85f, 0.38f, 0.48f);

  V3 c = cream;
  const float orange_w = SmoothStep(0.52f, 0.56f, Fbm(p * 30.0f + V3(3.1f, 1.7f, 5.3f), 1));
  if (orange_w > 0) {
    const float stripe = std::sin(2 * float(M_PI) * (p.z() * 55.0f + 2.0f * Fbm(p * 18.0f, 7)));
    c = Mix(c, Mix(orange, tabby, SmoothStep(0.2f, 0.5f, stripe)), orange_w);
  }
  c = Mix(c, dark, SmoothStep(0.58f, 0.62f, Fbm(p * 24.0f + V3(7.7f, 2.3f, 9.1f), 4)));
  V3 spot;
  if (Spot(p, spot)) c = spot;
  // Fine grain so that no region is flat (mutual-information alignment needs texture).
  return c * (0.85f + 0.3f * Noise(p * 400.0f, 11));
}

}  // namespace er::hal::sim
