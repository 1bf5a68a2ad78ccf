#include "common/photometry.h"

#include <algorithm>
#include <cmath>

#include "common/srgb.h"

namespace er {

bool Photometry::IsIdentity() const {
  bool flat = width == 0;
  for (double v : vignetting) flat = flat && v == 0;
  return inverse_response.empty() && flat && white_balance[0] == 1 && white_balance[1] == 1 &&
         white_balance[2] == 1;
}

double Photometry::InverseResponse(double code) const {
  if (inverse_response.empty()) return SrgbToLinear255(static_cast<float>(code));
  code = std::clamp(code, 0.0, 255.0);
  const int z = std::min(254, static_cast<int>(code));
  const double t = code - z;
  return (1 - t) * inverse_response[static_cast<std::size_t>(z)] + t * inverse_response[static_cast<std::size_t>(z) + 1];
}

double Photometry::Vignetting(double x, double y) const {
  if (width <= 0 || height <= 0) return 1.0;
  const double half_diagonal = 0.5 * std::hypot(width, height);
  const double dx = (x - vignetting_centre_px[0]) / half_diagonal;
  const double dy = (y - vignetting_centre_px[1]) / half_diagonal;
  const double r2 = dx * dx + dy * dy;
  return 1 + r2 * (vignetting[0] + r2 * (vignetting[1] + r2 * vignetting[2]));
}

Status Photometry::Check() const {
  for (double g : white_balance)
    if (!(g > 0.05 && g < 20)) return {Code::kInvalidArgument, "white_balance: gains must lie in (0.05, 20)"};
  if (!inverse_response.empty()) {
    if (inverse_response.size() != 256)
      return {Code::kInvalidArgument, "inverse_response: expected 256 values, one per 8-bit code"};
    if (std::abs(inverse_response[255] - 1) > 1e-6)
      return {Code::kInvalidArgument, "inverse_response: the value at code 255 must be 1"};
    if (inverse_response[0] < 0) return {Code::kInvalidArgument, "inverse_response: negative at code 0"};
    for (std::size_t c = 1; c < 256; ++c)
      if (inverse_response[c] < inverse_response[c - 1])
        return {Code::kInvalidArgument, "inverse_response: decreasing at code " + std::to_string(c)};
  }
  if (width > 0) {
    // The corners are where a radial polynomial goes wrong first.
    for (double x : {0.0, static_cast<double>(width)})
      for (double y : {0.0, static_cast<double>(height)})
        if (!(Vignetting(x, y) > 0.05 && Vignetting(x, y) < 2))
          return {Code::kInvalidArgument, "vignetting: the relative illumination at the image's corners must lie in (0.05, 2)"};
  }
  return Status::Ok();
}

nlohmann::json PhotometryToJson(const Photometry& p) {
  nlohmann::json j = {{"white_balance", p.white_balance}};
  if (!p.inverse_response.empty()) j["inverse_response"] = p.inverse_response;
  if (p.width > 0)
    j["vignetting"] = {{"coefficients", p.vignetting},
                       {"centre_px", p.vignetting_centre_px},
                       {"width", p.width},
                       {"height", p.height}};
  return j;
}

void ReadPhotometry(JsonReader& r, Photometry& out) {
  if (r.Has("inverse_response")) out.inverse_response = r.Numbers("inverse_response", {}, 256);
  const std::vector<double> wb = r.Numbers("white_balance", {1, 1, 1}, 3);
  if (wb.size() == 3) out.white_balance = {wb[0], wb[1], wb[2]};
  r.Object("vignetting", [&](JsonReader& vr) {
    const std::vector<double> v = vr.Numbers("coefficients", {}, 3, true);
    const std::vector<double> c = vr.Numbers("centre_px", {}, 2, true);
    out.width = static_cast<int>(vr.Integer("width", 0, 1, 1 << 16, true));
    out.height = static_cast<int>(vr.Integer("height", 0, 1, 1 << 16, true));
    if (v.size() == 3) out.vignetting = {v[0], v[1], v[2]};
    if (c.size() == 2) out.vignetting_centre_px = {c[0], c[1]};
  });
  // Check's messages lead with the key they are about.
  if (Status s = out.Check(); !s.ok()) {
    const std::string& m = s.message();
    const std::size_t colon = m.find(": ");
    r.Fail(m.substr(0, colon), m.substr(colon + 2));
  }
}

Status PhotometryFromJson(const nlohmann::json& j, Photometry& out, const std::string& where) {
  Problems problems;
  JsonReader r(j, where, problems);
  Photometry p;
  ReadPhotometry(r, p);
  r.Finish();
  if (!problems.empty()) return problems.ToStatus(where);
  out = p;
  return Status::Ok();
}

}  // namespace er
