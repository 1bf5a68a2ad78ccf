#pragma once
// The sub-pixel peak of a laser stripe along one image row or column, shared by the line-laser
// scanner (hal/drivers) and the calibration's stripe points (host/calibrate) so that both find
// the same stripe the same way.
namespace er {

// The sub-pixel peak of `n` values spaced `stride` apart: the centre of mass of (value -
// threshold / 2) over the window around the maximum, in sample units (0 = first sample's
// centre). False when the maximum is under the threshold.
bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak);

}  // namespace er
