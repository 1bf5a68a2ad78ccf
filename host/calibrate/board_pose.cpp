#include "host/calibrate/board_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace er {

bool BoardPoseFromDetection(const BoardDetection& d, const BoardSpec& b, const Intrinsics& k, Pose3& cam_from_board) {
  if (!d.usable() || d.ids.size() < 4) return false;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    const Vec3 p = BoardCornerPosition(b, d.ids[i]);
    object.emplace_back(p.x(), p.y(), p.z());
    // The project's camera model undoes the lens: the solver then sees an ideal unit pinhole.
    const Vec3 r = k.Unproject(d.pixels[i].x(), d.pixels[i].y());
    image.emplace_back(r.x() / r.z(), r.y() / r.z());
  }
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                    cv::SOLVEPNP_ITERATIVE))
    return false;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Mat3 r;
  cv::cv2eigen(R, r);
  cam_from_board = Pose3::Identity();
  cam_from_board.linear() = r;
  cam_from_board.translation() = Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return cam_from_board.translation().z() > 0;
}

}  // namespace er
