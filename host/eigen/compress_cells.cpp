#include "host/eigen/compress_cells.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <exception>
#include <mutex>
#include <string>
#include <thread>

namespace er {
namespace {

CellResult CompressOne(const CellInput& in, const CompressOptions& options) {
  CellEigenResult e = CompressCell(in.X, options.eigen);
  CellResult r;
  r.ratio = e.ratio;
  if (options.keep_eigenvalues) r.eigenvalues = std::move(e.eigenvalues), r.eigen_total = e.total;
  r.basis = std::move(e.basis);
  if (options.measure_error) {
    const Eigen::ArrayXXf diff = Synthesize(r.basis).array() - in.X.array();
    r.abs_error_sum = diff.abs().cast<double>().sum();
    r.sq_error_sum = diff.square().cast<double>().sum();
    r.max_abs_error = diff.abs().maxCoeff();
  }
  return r;
}

}  // namespace

Status CompressOptions::Check() const {
  ER_RETURN_IF_ERROR(eigen.Check());
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0 (0 = all cores)"};
  return Status::Ok();
}

CompressResult CompressCells(std::span<const CellInput> cells, const CompressOptions& options) {
  ThrowIfError(options.Check());
  for (const CellInput& c : cells)
    if (c.poses.size() != static_cast<std::size_t>(c.X.rows()))
      throw Error("cell " + std::to_string(c.cell_id) + ": " + std::to_string(c.poses.size()) +
                  " pose indices for " + std::to_string(c.X.rows()) + " rows");

  CompressResult out;
  out.cells.resize(cells.size());
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<std::size_t>(threads, std::max<std::size_t>(1, cells.size())));

  const auto t0 = std::chrono::steady_clock::now();
  // A shared counter hands out cells: cheap, balances cells of different sizes.
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mu;
  auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < cells.size();) {
      try {
        out.cells[i] = CompressOne(cells[i], options);
      } catch (...) {
        std::lock_guard lock(failure_mu);
        if (!failure) failure = std::current_exception();
        next = cells.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  CompressSummary& s = out.summary;
  s.cells = cells.size();
  s.seconds = seconds;
  s.threads = threads;
  double k_sum = 0, raw3n = 0, stored3n = 0, rawd = 0, storedd = 0, abs_sum = 0, sq_sum = 0, values = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const double M = static_cast<double>(cells[i].X.rows()), D = static_cast<double>(cells[i].X.cols());
    const double n3 = cells[i].texels > 0 ? 3.0 * cells[i].texels : D;
    const double k = out.cells[i].basis.k();
    k_sum += k;
    raw3n += M * n3;
    stored3n += k * (M + n3);
    rawd += M * D;
    storedd += k * (M + D);
    abs_sum += out.cells[i].abs_error_sum;
    sq_sum += out.cells[i].sq_error_sum;
    values += M * D;
    s.max_abs_error = std::max(s.max_abs_error, out.cells[i].max_abs_error);
  }
  if (!cells.empty()) s.avg_k = k_sum / static_cast<double>(cells.size());
  // A cell with k = 0 stores only its mean; with every cell so, the ratio is unbounded.
  s.compression_ratio = stored3n > 0 ? raw3n / stored3n : 0.0;
  s.compression_ratio_d = storedd > 0 ? rawd / storedd : 0.0;
  if (values > 0 && options.measure_error) {
    s.error_per_value = abs_sum / values;
    s.rms_error = std::sqrt(sq_sum / values);
  }
  return out;
}

}  // namespace er
