#pragma once
// Mutual information from a joint histogram, as MeshLab's mutual-information registration
// filter computes it: u (the model property, one scalar) and v (image intensity) each binned
// into `bins`; v is spread over its two nearest bins (linear "partial volume" binning) so the
// estimate changes smoothly with the pose, which the derivative-free search needs.
#include <vector>

namespace er {

class JointHistogram {
 public:
  // u values outside [u_min, u_max] and v outside [0, 1] are clamped.
  JointHistogram(int bins, float u_min, float u_max);
  void Clear();
  void Add(float u, float v);
  // In nats; 0 for an empty histogram.
  double MutualInformation() const;

 private:
  int bins_;
  float u_min_, u_scale_;
  std::vector<double> h_;
  double total_ = 0;
};

}  // namespace er
