#pragma once
// The camera's photometry (common/photometry.h) from a white-card pass: a white card filling the
// view, evenly lit, taken at a bracket of exposures (the frames' tagged exposure_us).
//   1. The inverse response g at each of the 256 codes, from the bracket: a pixel's light is
//      proportional to the exposure time, so log g(code) = log E + log t for every sampled pixel
//      and channel (Debevec and Malik, "Recovering high dynamic range radiance maps from
//      photographs", SIGGRAPH 1997: one linear least squares in log g and each sample's log E,
//      with a smoothness term). A polynomial in the code, as Mitsunaga and Nayar fit, cannot
//      follow a tone curve's power-law toe: 8 to 30 % off on the simulated camera's curve.
//   2. The flat field: each pixel's linearised value over the exposures is the card's radiance
//      times the relative illumination V(r) times the channel's gain; V (a radial polynomial about
//      a centre) and the three gains by Levenberg-Marquardt (Eigen's, as for the lights). The
//      gains relative to green are the white balance.
// The card is taken as uniform: a card that is not evenly lit bends the flat field with it.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "common/photometry.h"
#include "common/status.h"

namespace er {

struct PhotometryFitOptions {
  // Weight of the second-difference term against the data (with the hat weights of both in
  // [0, 1]): 200 gives 0.8 % worst relative error on the simulated tone curve over 12 exposures
  // one stop apart; 20 follows the noise (2 %), 1000 flattens the toe (7 %).
  double smoothness = 200;
  int samples = 400;            // pixel-channels of the card in the response fit
  int stride_px = 8;            // every stride-th pixel across and down
  double min_code = 2.0;        // codes at or below this are noise-bound, left out
  double max_code = 250.0;      // at or above this may be clipped, left out
  int min_exposures = 4;        // the bracket needs this many distinct exposures
  Status Check() const;
};

struct PhotometryFit {
  Photometry photometry;
  int frames = 0;               // white-card frames read
  int exposures = 0;            // distinct exposures in the bracket
  double response_rms = 0;      // of the ratio equations, relative to the linear values
  double flat_rms = 0;          // of the flat-field fit, relative
  int samples = 0;              // pixel-channels in the flat-field fit
  nlohmann::json ToJson() const;  // calibration.json's residuals.photometry
};

// The white-card frames (Subject::kWhiteCard) of the capture; throws er::Error (kNotFound) when
// there are none or the bracket is too short, naming what is missing.
PhotometryFit FitPhotometry(const Dataset& d, const PhotometryFitOptions& o);

}  // namespace er
