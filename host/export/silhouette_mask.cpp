#include "host/export/silhouette_mask.h"

#include <limits>

#include <opencv2/imgcodecs.hpp>

#include "common/atomic_file.h"
#include "common/status.h"

namespace er {

std::vector<std::uint8_t> SilhouetteMask(const RayCaster& caster, const Pose3& cam_from_world, const Intrinsics& k) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(k.width) * k.height, 0);
  const Mat3 world_from_cam = cam_from_world.linear().transpose();
  const Eigen::Vector3f eye = cam_from_world.inverse().translation().cast<float>();
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3f d = (world_from_cam * k.Unproject(x + 0.5, y + 0.5)).normalized().cast<float>();
      if (caster.Occluded(eye, d, 0.0f, std::numeric_limits<float>::infinity()))
        mask[static_cast<std::size_t>(y) * k.width + x] = 255;
    }
  return mask;
}

void WriteMaskPng(const std::string& path, const std::vector<std::uint8_t>& mask, int width, int height) {
  const cv::Mat m(height, width, CV_8UC1, const_cast<std::uint8_t*>(mask.data()));
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", m, png)) throw Error(path + ": cannot encode the mask", Code::kIo);
  ThrowIfError(WriteFileAtomic(path, png));
}

}  // namespace er
