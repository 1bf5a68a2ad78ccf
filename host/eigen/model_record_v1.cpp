// Version 1 cell records (read only): fixed u32 fields, u32 pose list, float32 mean, then V and
// G as float32 or per-column quantised u16 / u8 codes.
#include <cmath>

#include "host/eigen/model_record.h"

namespace er::model_record {
namespace {

template <typename Code>
void GetQuantised(ByteReader& r, Eigen::MatrixXf& A, const char* what) {
  std::vector<float> params(2 * static_cast<std::size_t>(A.cols()));
  r.GetArray(params.data(), params.size(), what);
  std::vector<Code> codes(static_cast<std::size_t>(A.rows()));
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    r.GetArray(codes.data(), codes.size(), what);
    const double lo = params[2 * j], s = params[2 * j + 1];
    for (Eigen::Index i = 0; i < A.rows(); ++i) A(i, j) = static_cast<float>(lo + s * codes[i]);
  }
}

std::uint64_t ArrayBytes(ModelStorage s, std::uint64_t rows, std::uint64_t k) {
  if (s == ModelStorage::kF32) return 4 * rows * k;
  return 8 * k + rows * k * (s == ModelStorage::kQ16 ? 2 : 1);
}

}  // namespace

ModelCell GetCellV1(ByteReader& r, ModelStorage s, std::uint32_t pose_count, const std::string& name) {
  ModelCell c;
  c.cell_id = r.Get<std::uint32_t>("cell id");
  const std::uint64_t M = r.Get<std::uint32_t>("M"), D = r.Get<std::uint32_t>("D"),
                      k = r.Get<std::uint32_t>("k"), nmean = r.Get<std::uint32_t>("mean count"),
                      nextra = r.Get<std::uint32_t>("extra count");
  const std::string id = name + ": cell " + std::to_string(c.cell_id) + ": ";
  if (M < 1 || D < 1) throw Error(id + "M = " + std::to_string(M) + ", D = " + std::to_string(D) + ": both must be >= 1", Code::kDataLoss);
  if (k > D) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > D = " + std::to_string(D), Code::kDataLoss);
  if (k > M) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > M = " + std::to_string(M), Code::kDataLoss);
  if (nmean != 1 && nmean != D) throw Error(id + "inconsistent sizes: mean count " + std::to_string(nmean) + " is neither 1 nor D = " + std::to_string(D), Code::kDataLoss);
  // Every size is below 2^32, so these products cannot overflow 64 bits.
  const std::uint64_t need = 4 * (M + nextra + nmean) + ArrayBytes(s, D, k) + ArrayBytes(s, M, k);
  if (need > r.remaining())
    throw Error(id + "inconsistent sizes: M = " + std::to_string(M) + ", D = " + std::to_string(D) +
                    ", k = " + std::to_string(k) + " need " + std::to_string(need) + " bytes, only " +
                    std::to_string(r.remaining()) + " left",
                Code::kDataLoss);
  c.poses.resize(M);
  r.GetArray(c.poses.data(), M, "poses");
  for (auto p : c.poses)
    if (p >= pose_count)
      throw Error(id + "pose index " + std::to_string(p) + " >= pose_count " + std::to_string(pose_count), Code::kDataLoss);
  c.extra.resize(nextra);
  r.GetArray(c.extra.data(), nextra, "extra");
  c.basis.mean.resize(nmean);
  r.GetArray(c.basis.mean.data(), nmean, "mean");
  c.basis.V.resize(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(k));
  c.basis.G.resize(static_cast<Eigen::Index>(M), static_cast<Eigen::Index>(k));
  for (Eigen::MatrixXf* A : {&c.basis.V, &c.basis.G}) {
    if (s == ModelStorage::kF32)
      r.GetArray(A->data(), static_cast<std::uint64_t>(A->size()), "float array");
    else if (s == ModelStorage::kQ16)
      GetQuantised<std::uint16_t>(r, *A, "q16 array");
    else
      GetQuantised<std::uint8_t>(r, *A, "q8 array");
  }
  return c;
}

}  // namespace er::model_record
