#pragma once
// The image side of the mutual information: v(T(x)) and its gradient, read from a smoothed
// copy of a colour image (intensity, or RGB, on a 0..1 scale) with bilinear interpolation.
#include <vector>

#include <Eigen/Core>

#include "common/image_io.h"

namespace er {

class AlignImage {
 public:
  // channels = 1: Rec. 709 luma of the 8-bit values; 3: R, G, B. Pixels whose every channel is
  // at or below `background_level` (0..1; negative: none) are background, see SetSmoothing.
  AlignImage(const RgbImage& rgb, int channels, double background_level = -1);

  // The object/background mask (1 / 0, one channel, no background of its own) as an image, for
  // the silhouette term: its blurred outline sits where the object's is, whatever the shading
  // near the rim. `level` (0..1) thresholds the channels' maximum (intensity: the luma) afresh,
  // for a background that is not black; negative: the background mask the image was built with.
  // Empty (width 0) when there is no background (or nothing but background).
  AlignImage MaskImage(double level = -1) const;

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  // Smooths the channels with a Gaussian of this sigma (pixels; 0: none). Gradients are central
  // differences (+-1 px) of the bilinear interpolant of the smoothed image: smoother than the
  // interpolant's own derivative, which jumps at every pixel edge and measurably slows the
  // search; set_exact_gradient(true) gives that exact derivative instead (always used at sigma 0).
  // With a background, the object's pixels are smoothed among themselves (normalised
  // convolution) and the silhouette stays where it is (a ramp of about a pixel): a plain blur
  // darkens the object's rim towards the background, and the model, whose rim points then read
  // too dark, slides inward (a bias of several pixels, mostly along the view axis, at sigma 4).
  // `sharp_silhouette` false: the silhouette blurs like the rest (a wider basin, biased).
  void SetSmoothing(double sigma_px, bool sharp_silhouette = true);
  double smoothing() const { return sigma_; }
  // The unsmoothed channel c (0..1, row-major), for searches that build their own pyramid.
  const std::vector<float>& raw(int c) const { return raw_[c]; }
  void set_exact_gradient(bool exact) { exact_gradient_ = exact; }

  // Values (and d/dx, d/dy per channel) at pixel position (x, y) where pixel centres sit at
  // integer + 0.5. Positions outside clamp to the border.
  void Sample(double x, double y, float* v, float* dvdx = nullptr, float* dvdy = nullptr) const;

 private:
  AlignImage() = default;
  int width_ = 0, height_ = 0, channels_ = 1;
  double sigma_ = -1;
  bool sharp_ = true;
  bool exact_gradient_ = false;
  void Interpolate(double x, double y, float* v, float* dvdx, float* dvdy) const;
  // Gradients are not stored: central differences of the interpolant cost four more lookups
  // and keep a rig's worth of images small.
  std::vector<std::vector<float>> raw_, smooth_;
  std::vector<float> mask_;  // 1 on the object, 0 on the background; empty: no background
};

}  // namespace er
