#include "host/report/cell_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace er {
bool CellOfLight(const SynthModel& m, std::size_t c, int light_id) {
  if (m.light_of_cell.size() != m.model.cells.size()) return true;
  const int want = light_id >= 0 ? light_id : (m.lights().empty() ? -1 : m.lights()[0]);
  return m.light_of_cell[c] == want;
}

std::size_t PickFigure6Cell(const SynthModel& m, int light_id) {
  std::size_t best = std::numeric_limits<std::size_t>::max();
  double best_rows = -1, best_spread = -1;
  for (std::size_t c = 0; c < m.model.cells.size(); ++c) {
    const CellBasis& b = m.model.cells[c].basis;
    if (b.k() < 3 || !CellOfLight(m, c, light_id)) continue;
    const double rows = b.rows();
    double spread = 0;
    for (int i = 0; i < 3; ++i) {
      const auto col = b.G.col(i).cast<double>();
      spread += (col.array() - col.mean()).square().sum();
    }
    if (rows > best_rows || (rows == best_rows && spread > best_spread)) best = c, best_rows = rows, best_spread = spread;
  }
  return best;
}

std::vector<double> LumaPeakOverMedian(const SynthModel& m) {
  std::vector<double> out(m.model.cells.size(), 0.0);
  for (std::size_t c = 0; c < m.model.cells.size(); ++c) {
    const CellBasis& b = m.model.cells[c].basis;
    if (b.rows() == 0) continue;
    const int N = std::min(m.texels[c], b.dims());
    const Eigen::MatrixXf R = Synthesize(b);
    std::vector<double> y(static_cast<std::size_t>(R.rows()));
    for (Eigen::Index r = 0; r < R.rows(); ++r) y[r] = R.row(r).head(N).cast<double>().mean();
    const double peak = *std::max_element(y.begin(), y.end());
    std::nth_element(y.begin(), y.begin() + y.size() / 2, y.end());
    out[c] = peak - y[y.size() / 2];
  }
  return out;
}

std::vector<std::size_t> HighestKCells(const SynthModel& m, double fraction, int light_id) {
  std::vector<std::size_t> ids;
  for (std::size_t c = 0; c < m.model.cells.size(); ++c)
    if (CellOfLight(m, c, light_id)) ids.push_back(c);
  std::stable_sort(ids.begin(), ids.end(), [&](std::size_t a, std::size_t b) {
    return m.model.cells[a].basis.k() > m.model.cells[b].basis.k();
  });
  const std::size_t n = std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(fraction * ids.size())), 1, ids.size());
  ids.resize(std::min(n, ids.size()));
  return ids;
}

}  // namespace er
