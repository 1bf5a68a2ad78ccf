#pragma once
// Caps the OpenMP threads Open3D's parallel loops use while it lives, and restores the previous
// cap after. Open3D's ICP and information-matrix sums reduce per-thread partial sums in the order
// the threads finish, so with more than one thread the same input gives results that differ in
// the last bits from run to run, and those differences change the Poisson mesh downstream.
#include <omp.h>

namespace er {

class OmpThreadLimit {
 public:
  // threads <= 0 leaves the cap as it is.
  explicit OmpThreadLimit(int threads) : previous_(omp_get_max_threads()), active_(threads > 0) {
    if (active_) omp_set_num_threads(threads);
  }
  ~OmpThreadLimit() {
    if (active_) omp_set_num_threads(previous_);
  }
  OmpThreadLimit(const OmpThreadLimit&) = delete;
  OmpThreadLimit& operator=(const OmpThreadLimit&) = delete;

 private:
  int previous_;
  bool active_;
};

}  // namespace er
