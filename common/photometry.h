#pragma once
// A colour camera's photometric calibration: what turns its 8-bit codes into the linear light
// the scene alone decides, as a flat, neutral, linear camera would record it. Three parts, each
// estimated by `etex calibrate` from white-card frames (host/calibrate/photometry_fit.h):
//   - the inverse response g: code -> linear exposure (a camera's tone curve is not linear and
//     rarely exactly sRGB);
//   - the white balance: the camera's gain per channel relative to green on a neutral surface;
//   - the relative illumination (vignetting): how much light reaches each pixel relative to the
//     centre of the field, a radial polynomial.
// A default Photometry is the identity for sRGB frames (imported data, an uncalibrated camera).
#include <array>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "common/status.h"

namespace er {

struct Photometry {
  // g at each 8-bit code 0..255 (linear light, non-decreasing, g(255) = 1; fractional codes
  // interpolate linearly). Empty: the sRGB transfer.
  std::vector<double> inverse_response;
  // The camera's gain on R, G, B relative to G (a neutral surface reads g = gain * its light).
  std::array<double, 3> white_balance{1, 1, 1};
  // V(r) = 1 + v[0] r^2 + v[1] r^4 + v[2] r^6, r the distance from `vignetting_centre_px` over
  // the image's half-diagonal. The centre is in pixels of the `width` x `height` image (pixel
  // centres at +0.5); a lens's optical centre is near, not at, its principal point.
  std::array<double, 3> vignetting{0, 0, 0};
  std::array<double, 2> vignetting_centre_px{0, 0};
  int width = 0, height = 0;  // 0: no vignetting measured (V = 1)

  bool IsIdentity() const;
  // Linear exposure 0..1 of code v (0..255) through the inverse response.
  double InverseResponse(double code) const;
  // The relative illumination at pixel position (x, y) of an image of this size.
  double Vignetting(double x, double y) const;
  Status Check() const;  // g monotone with g(255) = 1, positive gains and V over the image
};

// calibration.json's $.photometry ("inverse_response", "white_balance", "vignetting": {
// "centre_px", "coefficients", "width", "height"}); absent keys keep the identity's values.
nlohmann::json PhotometryToJson(const Photometry& p);
Status PhotometryFromJson(const nlohmann::json& j, Photometry& out, const std::string& where);
// The same through a reader already inside a document (rig-config's $.calibration.photometry).
void ReadPhotometry(JsonReader& r, Photometry& out);

}  // namespace er
