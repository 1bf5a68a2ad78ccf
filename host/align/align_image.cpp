#include "host/align/align_image.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace er {

AlignImage::AlignImage(const RgbImage& rgb, int channels, double background_level)
    : width_(rgb.width), height_(rgb.height), channels_(channels == 3 ? 3 : 1) {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  raw_.assign(channels_, std::vector<float>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = rgb.data.data() + 3 * i;
    if (channels_ == 1) {
      raw_[0][i] = (0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]) / 255.0f;
    } else {
      for (int c = 0; c < 3; ++c) raw_[c][i] = p[c] / 255.0f;
    }
  }
  if (background_level >= 0) {
    mask_.assign(n, 0.0f);
    const int level = static_cast<int>(std::floor(background_level * 255.0));
    std::size_t fg = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* p = rgb.data.data() + 3 * i;
      mask_[i] = std::max({p[0], p[1], p[2]}) > level ? 1.0f : 0.0f;
      fg += mask_[i] > 0;
    }
    if (fg == n) mask_.clear();  // no background at all: a plain blur
  }
  SetSmoothing(0);
}

AlignImage AlignImage::MaskImage(double level) const {
  AlignImage m;
  std::vector<float> mask;
  if (level < 0) {
    mask = mask_;
  } else {
    const std::size_t n = static_cast<std::size_t>(width_) * height_;
    mask.assign(n, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      float v = 0;
      for (int c = 0; c < channels_; ++c) v = std::max(v, raw_[c][i]);
      mask[i] = v > level ? 1.0f : 0.0f;
    }
  }
  double fg = 0;
  for (float v : mask) fg += v;
  if (mask.empty() || fg == 0 || fg == static_cast<double>(mask.size())) return m;
  m.width_ = width_;
  m.height_ = height_;
  m.channels_ = 1;
  m.raw_.assign(1, std::move(mask));
  m.SetSmoothing(0);
  return m;
}

void AlignImage::SetSmoothing(double sigma_px, bool sharp_silhouette) {
  if (sigma_px == sigma_ && sharp_silhouette == sharp_) return;
  sigma_ = sigma_px;
  sharp_ = sharp_silhouette;
  smooth_.assign(channels_, {});
  for (int c = 0; c < channels_; ++c) {
    if (sigma_px <= 0.05) {
      smooth_[c] = raw_[c];
      continue;
    }
    cv::Mat src(height_, width_, CV_32F, raw_[c].data());
    cv::Mat dst;
    if (mask_.empty()) {
      cv::GaussianBlur(src, dst, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REPLICATE);
      smooth_[c].assign(dst.ptr<float>(0), dst.ptr<float>(0) + dst.total());
      continue;
    }
    cv::Mat m(height_, width_, CV_32F, mask_.data()), num, den;
    cv::GaussianBlur(src.mul(m), num, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REPLICATE);
    cv::GaussianBlur(m, den, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REPLICATE);
    // The blurred mask crosses 0.5 on a straight silhouette with slope 1 / (sigma sqrt(2 pi)) per
    // pixel: a ramp over about two pixels there.
    const float slope = static_cast<float>(sigma_px * std::sqrt(2 * M_PI) / 2);
    std::vector<float>& out = smooth_[c];
    out.resize(static_cast<std::size_t>(width_) * height_);
    const float* pn = num.ptr<float>(0);
    const float* pd = den.ptr<float>(0);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const float ramp = sharp_silhouette ? std::clamp(0.5f + (pd[i] - 0.5f) * slope, 0.0f, 1.0f) : pd[i];
      out[i] = pd[i] > 1e-4f ? pn[i] / pd[i] * ramp : 0.0f;
    }
  }
}

void AlignImage::Interpolate(double x, double y, float* v, float* dvdx, float* dvdy) const {
  // Pixel centres at integer + 0.5: shift to index space.
  const double fx = std::clamp(x - 0.5, 0.0, width_ - 1.0);
  const double fy = std::clamp(y - 0.5, 0.0, height_ - 1.0);
  const int x0 = std::min(static_cast<int>(fx), std::max(width_ - 2, 0));
  const int y0 = std::min(static_cast<int>(fy), std::max(height_ - 2, 0));
  const int x1 = std::min(x0 + 1, width_ - 1), y1 = std::min(y0 + 1, height_ - 1);
  const float ax = static_cast<float>(fx - x0), ay = static_cast<float>(fy - y0);
  const std::size_t i00 = static_cast<std::size_t>(y0) * width_ + x0;
  const std::size_t i01 = static_cast<std::size_t>(y0) * width_ + x1;
  const std::size_t i10 = static_cast<std::size_t>(y1) * width_ + x0;
  const std::size_t i11 = static_cast<std::size_t>(y1) * width_ + x1;
  // The derivative of the interpolant itself, so that Eq. 6 is the exact derivative of the
  // estimate the search computes (zero where the position is clamped at the border).
  const bool inside_x = x - 0.5 > 0 && x - 0.5 < width_ - 1;
  const bool inside_y = y - 0.5 > 0 && y - 0.5 < height_ - 1;
  for (int c = 0; c < channels_; ++c) {
    const std::vector<float>& s = smooth_[c];
    const float top = s[i00] + ax * (s[i01] - s[i00]);
    const float bottom = s[i10] + ax * (s[i11] - s[i10]);
    v[c] = top + ay * (bottom - top);
    if (dvdx) dvdx[c] = inside_x ? (1 - ay) * (s[i01] - s[i00]) + ay * (s[i11] - s[i10]) : 0.0f;
    if (dvdy) dvdy[c] = inside_y ? bottom - top : 0.0f;
  }
}

void AlignImage::Sample(double x, double y, float* v, float* dvdx, float* dvdy) const {
  // Unsmoothed (the polish level), the +-1 px differences straddle two pixels of a sharp edge and
  // leave the search ~0.05 px further from the truth (rig, median) than the exact derivative.
  const bool exact = exact_gradient_ || sigma_ <= 0.05;
  if (exact || (!dvdx && !dvdy)) return Interpolate(x, y, v, dvdx, dvdy);
  Interpolate(x, y, v, nullptr, nullptr);
  float a[3], b[3];
  if (dvdx) {
    Interpolate(x + 1, y, a, nullptr, nullptr);
    Interpolate(x - 1, y, b, nullptr, nullptr);
    for (int c = 0; c < channels_; ++c) dvdx[c] = 0.5f * (a[c] - b[c]);
  }
  if (dvdy) {
    Interpolate(x, y + 1, a, nullptr, nullptr);
    Interpolate(x, y - 1, b, nullptr, nullptr);
    for (int c = 0; c < channels_; ++c) dvdy[c] = 0.5f * (a[c] - b[c]);
  }
}

}  // namespace er
