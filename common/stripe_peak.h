#pragma once
// The sub-pixel peaks of a laser stripe along one image row or column, shared by the line-laser
// scanner (hal/drivers) and the calibration's stripe points (host/calibrate) so that both find
// the stripe the same way.
namespace er {

// A line-laser profile keeps at most this many peaks per image row (or column).
inline constexpr int kMaxStripePeaks = 8;

// Up to max_peaks peaks of `n` values spaced `stride` apart: the brightest local maxima at or
// above the threshold (a saturated plateau counts once, at its middle), each more than
// 2 * window samples from a brighter one taken before it, since one light sheet lights two
// surfaces in one row where a part stands in front of another (a turntable object's handle or
// tail before its body). Each is refined to the centre of mass of (value - threshold / 2) over
// the window around it, in sample units (0 = first sample's centre). Written to pos[] and
// peak[] (the maximum's value) in increasing position; returns how many.
int FindStripePeaks(const float* values, int n, int stride, double threshold, int window, int max_peaks,
                    double* pos, double* peak);

// The brightest peak alone (FindStripePeaks with max_peaks 1): a stripe on a flat board.
bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak);

}  // namespace er
