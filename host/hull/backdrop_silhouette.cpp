#include "host/hull/backdrop_silhouette.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/frame_photometry.h"
#include "common/srgb.h"
#include "host/hull/mask_morphology.h"

namespace er {
namespace {

// The angle between two table angles, in [0, 180].
double AngleApart(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// Is a pixel the object: its linear colour f against the backdrop's b.
bool Differs(const float f[3], const float b[3], const BackdropOptions& o) {
  const float bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
  const float ff = f[0] + f[1] + f[2];
  if (bb < 1e-8f) return ff > 3 * o.min_brightening_linear;  // a black backdrop: any light is the object
  // The brightness ratio alpha that scales the backdrop's colour nearest the frame's.
  const float alpha = (f[0] * b[0] + f[1] * b[1] + f[2] * b[2]) / bb;
  float cd = 0;
  for (int c = 0; c < 3; ++c) cd += (f[c] - alpha * b[c]) * (f[c] - alpha * b[c]);
  cd = std::sqrt(cd);
  // Relative to the pixel's own brightness (a dark object part's colour differs by little light),
  // and above the noise in absolute terms.
  if (cd > o.min_colour_distortion * alpha * std::sqrt(bb) && cd > o.min_colour_distortion_linear) return true;
  const float b_sum = b[0] + b[1] + b[2];
  if (alpha > o.min_brightening && ff - b_sum > 3 * o.min_brightening_linear) return true;
  return alpha < o.min_shadow_ratio;
}

}  // namespace

Status BackdropOptions::Check() const {
  if (!(min_colour_distortion > 0)) return {Code::kInvalidArgument, "min_colour_distortion: must be > 0"};
  if (!(min_brightening > 1)) return {Code::kInvalidArgument, "min_brightening: must be > 1"};
  if (!(min_shadow_ratio >= 0 && min_shadow_ratio < 1)) return {Code::kInvalidArgument, "min_shadow_ratio: in [0, 1)"};
  if (close_px < 0 || close_px > 50) return {Code::kInvalidArgument, "close_px: in [0, 50]"};
  if (min_blob_px < 0) return {Code::kInvalidArgument, "min_blob_px: must be >= 0"};
  return Status::Ok();
}

Mask BackdropSilhouette(const RgbImage& frame, const RgbImage& backdrop, const BackdropOptions& o) {
  if (frame.width != backdrop.width || frame.height != backdrop.height)
    throw Error("backdrop: a " + std::to_string(backdrop.width) + "x" + std::to_string(backdrop.height) +
                    " backdrop for a " + std::to_string(frame.width) + "x" + std::to_string(frame.height) + " frame",
                Code::kInvalidArgument);
  std::array<float, 256> linear{};
  for (int v = 0; v < 256; ++v) linear[v] = SrgbToLinear255(static_cast<float>(v));
  cv::Mat fg(frame.height, frame.width, CV_8U, cv::Scalar(0));
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const std::uint8_t *p = frame.At(x, y), *q = backdrop.At(x, y);
      const float f[3] = {linear[p[0]], linear[p[1]], linear[p[2]]};
      const float b[3] = {linear[q[0]], linear[q[1]], linear[q[2]]};
      if (Differs(f, b, o)) fg.at<std::uint8_t>(y, x) = 255;
    }
  DropSmallBlobs(fg, o.min_blob_px);
  if (o.close_px > 0) cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, Disc(o.close_px));
  return MaskFromMat(fg);
}

BackdropFrames::BackdropFrames(const std::string& capture_dir) {
  ThrowIfError(OpenDataset(capture_dir, capture_, /*check=*/false));
  ThrowIfError(DatasetPhotometry(capture_, photometry_));
  for (const FrameTag* t : capture_.Frames(Pass::kCalibration))
    if (t->subject == Subject::kBackdrop) by_light_[t->light_id].emplace_back(t->commanded_angle_deg, t);
  if (by_light_.empty())
    throw Error(capture_dir + ": no backdrop frames (a calibration pass with \"subject\": \"backdrop\")", Code::kNotFound);
}

RgbImage BackdropFrames::Nearest(int light_id, double table_angle_deg, double max_deg) const {
  const auto it = by_light_.find(light_id);
  if (it == by_light_.end())
    throw Error(capture_.dir + ": no backdrop frames under light " + std::to_string(light_id), Code::kNotFound);
  const FrameTag* best = nullptr;
  double best_d = 1e9;
  for (const auto& [angle, t] : it->second)
    if (AngleApart(angle, table_angle_deg) < best_d) {
      best_d = AngleApart(angle, table_angle_deg);
      best = t;
    }
  if (best_d > max_deg)
    throw Error(capture_.dir + ": the nearest backdrop under light " + std::to_string(light_id) + " is " +
                    std::to_string(best_d) + " deg from table angle " + std::to_string(table_angle_deg) +
                    " (the backdrop pass must take the colour pass's stops)",
                Code::kNotFound);
  RgbImage img;
  ThrowIfError(ReadPng(capture_.PathOf(*best), img));
  ThrowIfError(CorrectFrame(photometry_, img).Prefixed(capture_.PathOf(*best)));
  return img;
}

}  // namespace er
