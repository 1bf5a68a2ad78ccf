#include "host/cells/cell_options.h"

namespace er {

const char* CellSizeModeName(CellSizeMode m) {
  return m == CellSizeMode::kFixed ? "fixed" : m == CellSizeMode::kAdaptive ? "adaptive" : "chart";
}

CellSizeMode ParseCellSizeMode(const std::string& s) {
  if (s == "fixed") return CellSizeMode::kFixed;
  if (s == "adaptive") return CellSizeMode::kAdaptive;
  if (s == "chart") return CellSizeMode::kChart;
  throw Error("cell size '" + s + "': expected fixed, adaptive or chart");
}

Status CellOptions::Check() const {
  if (!(texel_px > 0.05 && texel_px <= 64))
    return {Code::kInvalidArgument, "texel_px must be in (0.05, 64]"};
  if (max_side < 1 || max_side > 256) return {Code::kInvalidArgument, "max_side must be in [1, 256]"};
  if (!(min_visible >= 0 && min_visible <= 1))
    return {Code::kInvalidArgument, "min_visible must be in [0, 1]"};
  if (impute_iters < 0 || impute_iters > 50)
    return {Code::kInvalidArgument, "impute_iters must be in [0, 50]"};
  if (unmix_subsamples < 0 || unmix_subsamples > 8)
    return {Code::kInvalidArgument, "unmix_subsamples must be in [0, 8]"};
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0"};
  if (!(memory_mb >= 16)) return {Code::kInvalidArgument, "memory_mb must be >= 16"};
  if (progress_every < 0) return {Code::kInvalidArgument, "progress_every must be >= 0"};
  if (cell_size == CellSizeMode::kChart) ER_RETURN_IF_ERROR(ChartFor().Check());
  return Status::Ok();
}

}  // namespace er
