#include "host/eigen/model_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "common/crc32c.h"
#include "host/eigen/compress_cells.h"
#include "host/eigen/synthetic_cells.h"

namespace er {
namespace {

// A few cells of different shapes: per-texel and scalar means, and a constant cell (k = 0).
Model SampleModel() {
  Model m;
  m.pose_count = 50;
  m.meta = {{"cell_layout", {{"texels", 36}, {"chroma", "4:1:1"}}}, {"angles_deg", {0.0, 7.2}}, {"light_id", 0}};
  struct Shape { int M, D; MeanMode mean; bool constant; };
  const Shape shapes[] = {{50, 54, MeanMode::kPerTexel, false},
                          {20, 90, MeanMode::kScalar, false},
                          {50, 12, MeanMode::kPerTexel, false},
                          {8, 30, MeanMode::kPerTexel, true}};
  std::uint32_t id = 100;
  for (const Shape& s : shapes) {
    Eigen::MatrixXf X = s.constant ? Eigen::MatrixXf::Constant(s.M, s.D, 42.5f)
                                   : MakeSyntheticCell({.poses = s.M, .values = s.D, .seed = id});
    EigenOptions o;
    o.mean = s.mean;
    ModelCell c;
    c.cell_id = id++;
    c.basis = CompressCell(X, o).basis;
    for (int i = 0; i < s.M; ++i) c.poses.push_back(static_cast<std::uint32_t>((i * 7) % 50));
    c.extra = {static_cast<std::int32_t>(id), -3, 1 << 20};
    m.cells.push_back(std::move(c));
  }
  return m;
}

std::vector<std::uint8_t> Encode(const Model& m, const std::string& quant, int version = kModelVersion) {
  ModelWriteOptions o;
  o.encoding = ParseModelEncoding(quant);
  o.zstd_level = 3;  // fast in tests; the level does not change what is decoded
  o.version = version;
  return EncodeModel(m, o);
}

Model Decode(const std::vector<std::uint8_t>& b) { return DecodeModel(b, "test.etex"); }

// The error message of decoding b, or "" if it decodes.
std::string DecodeError(const std::vector<std::uint8_t>& b) {
  try {
    Decode(b);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kDataLoss) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("test.etex: ", 0), 0u) << e.what();
    return e.what();
  }
  return "";
}

// The mean is float32 in f32 files and quantised like V and G otherwise (checked separately).
void ExpectSameShape(const Model& a, const Model& b, bool exact_mean = true) {
  EXPECT_EQ(a.meta, b.meta);
  EXPECT_EQ(a.pose_count, b.pose_count);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    EXPECT_EQ(a.cells[i].cell_id, b.cells[i].cell_id);
    EXPECT_EQ(a.cells[i].poses, b.cells[i].poses);
    EXPECT_EQ(a.cells[i].extra, b.cells[i].extra);
    if (exact_mean) {
      EXPECT_EQ(a.cells[i].basis.mean, b.cells[i].basis.mean);
    }
    EXPECT_EQ(a.cells[i].basis.mean.size(), b.cells[i].basis.mean.size());
    EXPECT_EQ(a.cells[i].basis.V.rows(), b.cells[i].basis.V.rows());
    EXPECT_EQ(a.cells[i].basis.k(), b.cells[i].basis.k());
    EXPECT_EQ(a.cells[i].basis.G.rows(), b.cells[i].basis.G.rows());
  }
}

TEST(ModelFile, Float32RoundTripIsExact) {
  const Model m = SampleModel();
  for (int version : {2, 3})
    for (const char* quant : {"f32", "f32z"}) {
      const std::vector<std::uint8_t> b = Encode(m, quant, version);
      EXPECT_EQ(b[8], version);
      const Model r = Decode(b);
      ExpectSameShape(m, r);
      EXPECT_EQ(ModelEncodingName(r.encoding), quant);
      for (std::size_t i = 0; i < m.cells.size(); ++i) {
        EXPECT_TRUE(m.cells[i].basis.V == r.cells[i].basis.V) << quant << " v" << version;
        EXPECT_TRUE(m.cells[i].basis.G == r.cells[i].basis.G) << quant << " v" << version;
      }
    }
}

// The step of a quantised column, from docs/model-format.md (not from the writer's code):
//   v2: (hi - lo) / L, L = 2^bits - 1, rounded to float;
//   v3: the smallest 2^((e - 2048) / 16) >= (hi - lo) / (L - 1); a constant column is exact.
double ColumnStep(float lo, float hi, int bits, int version) {
  const double L = std::ldexp(1.0, bits) - 1, range = static_cast<double>(hi) - lo;
  if (version == 2) return static_cast<float>(range / L);
  if (range == 0) return 0;
  int e = static_cast<int>(std::floor(16 * std::log2(range / (L - 1)))) - 2;
  while (std::exp2((e - 2048) / 16.0) < range / (L - 1) * (1 - 1e-12)) ++e;
  return std::exp2((e - 2048) / 16.0);
}

// Per-column bound of the quantised modes, derived from how they are coded (u = 2^-24):
//   v2: code c = round((x - lo) / s) in double: |x - (lo + s c)| <= s / 2, or <= (hi - lo) u
//   when clamped to L (lo + L s >= hi - (hi - lo) u); s = fl((hi - lo) / L) is within
//   (1 + u) of the exact quotient;
//   v3: c = round(x / s) - offset, exact grid steps: |x - (offset + c) s| <= s / 2 (plus the
//   double division's 2^-52 |x|);
//   both: decoding in double is exact to 2^-53 and rounds once to float, <= u (|lo| + |hi| + s).
double ColumnBound(float lo, float hi, int bits, int version) {
  const double u = std::ldexp(1.0, -24);
  const double range = static_cast<double>(hi) - lo, s = ColumnStep(lo, hi, bits, version);
  const double mag = std::abs(lo) + std::abs(hi);
  if (version == 2) return s * (1 + u) / 2 + range * u + u * (mag + s);
  return s / 2 + u * (mag + s);
}

// Checks every value of A against its column's bound and returns per-column bounds (for the
// synthesis bound) and the largest error seen relative to half a step.
Eigen::VectorXd CheckQuantised(const Eigen::MatrixXf& A, const Eigen::MatrixXf& Q, int bits, int version,
                               double& worst_rel) {
  Eigen::VectorXd bounds(A.cols());
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    const float lo = A.col(j).minCoeff(), hi = A.col(j).maxCoeff();
    bounds(j) = ColumnBound(lo, hi, bits, version);
    const double half_step = ColumnStep(lo, hi, bits, version) / 2;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      const double err = std::abs(static_cast<double>(A(i, j)) - Q(i, j));
      EXPECT_LE(err, bounds(j)) << "v" << version << " bits " << bits << " (" << i << ", " << j << ")";
      if (half_step > 0) worst_rel = std::max(worst_rel, err / half_step);
    }
  }
  return bounds;
}

TEST(ModelFile, QuantisedRoundTripWithinDerivedBound) {
  const Model m = SampleModel();
  for (int version : {2, 3})
    for (auto [quant, bits] : {std::pair{"q16", 16}, std::pair{"q8", 8}}) {
      const Model r = Decode(Encode(m, quant, version));
      ExpectSameShape(m, r, false);
      EXPECT_EQ(ModelEncodingName(r.encoding), quant);
      double worst_rel = 0;
      for (std::size_t c = 0; c < m.cells.size(); ++c) {
        const CellBasis& a = m.cells[c].basis;
        const CellBasis& q = r.cells[c].basis;
        const Eigen::VectorXd eV = CheckQuantised(a.V, q.V, bits, version, worst_rel);
        const Eigen::VectorXd eG = CheckQuantised(a.G, q.G, bits, version, worst_rel);
        const Eigen::Map<const Eigen::MatrixXf> am(a.mean.data(), static_cast<Eigen::Index>(a.mean.size()), 1);
        const Eigen::Map<const Eigen::MatrixXf> qm(q.mean.data(), static_cast<Eigen::Index>(q.mean.size()), 1);
        const double eM = CheckQuantised(am, qm, bits, version, worst_rel)(0);
        // A constant column (the scalar mean, the constant cell) is exact in v3.
        if (version == 3 && a.mean.size() == 1) {
          EXPECT_EQ(a.mean[0], q.mean[0]);
        }
        // Synthesis: |dR_md| <= sum_j |dG_mj||V_dj| + |G_mj||dV_dj| + |dG_mj||dV_dj|, plus float
        // rounding of the two products (k terms of size |G||V|).
        const Eigen::MatrixXd absG = a.G.cast<double>().cwiseAbs(), absV = a.V.cast<double>().cwiseAbs();
        const Eigen::MatrixXd dG = Eigen::VectorXd::Ones(a.rows()) * eG.transpose();
        const Eigen::MatrixXd dV = Eigen::VectorXd::Ones(a.dims()) * eV.transpose();
        const Eigen::MatrixXd bound = dG * absV.transpose() + absG * dV.transpose() + dG * dV.transpose() +
                                      absG * absV.transpose() * 1e-6 + Eigen::MatrixXd::Constant(a.rows(), a.dims(), 1e-4 + eM);
        const Eigen::MatrixXd diff = (Synthesize(a) - Synthesize(q)).cast<double>().cwiseAbs();
        EXPECT_TRUE((diff.array() <= bound.array()).all()) << quant << " v" << version << " cell " << c;
      }
      // The codes really are quantised (errors reach a good part of half a step) but never past it.
      EXPECT_GT(worst_rel, 0.5) << quant << " v" << version;
      EXPECT_LE(worst_rel, 1.0 + 1e-3) << quant << " v" << version;
    }
}

TEST(ModelFile, QuantisedFilesAreSmaller) {
  const Model m = SampleModel();
  const std::size_t f32 = Encode(m, "f32").size(), q16 = Encode(m, "q16").size(), q8 = Encode(m, "q8").size();
  EXPECT_LT(q16, f32 * 6 / 10);
  EXPECT_LT(q8, q16);
}

TEST(ModelFile, WriteIsAtomicAndReadBack) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("etex_model_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/m.etex";
  const Model m = SampleModel();
  WriteModel(path, m, {});
  const Model r = ReadModel(path);
  ExpectSameShape(m, r, false);  // the default storage (q16) quantises the mean
  // Nothing left behind but the model itself.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
  EXPECT_THROW(ReadModel(dir + "/missing.etex"), Error);
  std::filesystem::remove_all(dir);
}

TEST(ModelFile, WriterRejectsInconsistentCells) {
  Model m = SampleModel();
  m.cells[0].poses.pop_back();
  EXPECT_THROW(Encode(m, "f32"), Error);
  m = SampleModel();
  m.cells[1].poses[0] = 50;  // == pose_count
  EXPECT_THROW(Encode(m, "f32"), Error);
  EXPECT_THROW(ParseModelEncoding("q4"), Error);
  ModelWriteOptions o;
  o.zstd_level = 0;
  EXPECT_FALSE(o.Check().ok());
}

TEST(ModelFile, BodyByteFlipIsCrcMismatch) {
  for (const char* quant : {"f32", "q16", "q8"}) {
    const std::vector<std::uint8_t> good = Encode(SampleModel(), quant);
    for (std::size_t at : {kModelHeaderSize + 3, good.size() / 2, good.size() - 1}) {
      std::vector<std::uint8_t> b = good;
      b[at] ^= 0x10;
      EXPECT_NE(DecodeError(b).find("CRC mismatch: the meta or body is corrupt"), std::string::npos) << quant << " @" << at;
    }
  }
}

TEST(ModelFile, HeaderByteFlipIsHeaderCrcMismatch) {
  std::vector<std::uint8_t> b = Encode(SampleModel(), "q16");
  b[20] ^= 0x01;  // cell_count
  EXPECT_NE(DecodeError(b).find("header CRC mismatch"), std::string::npos);
}

TEST(ModelFile, TruncationAtAnyLength) {
  const std::vector<std::uint8_t> good = Encode(SampleModel(), "q8");
  for (std::size_t len : {std::size_t{0}, std::size_t{5}, std::size_t{9}, std::size_t{40}, std::size_t{63}}) {
    const std::vector<std::uint8_t> b(good.begin(), good.begin() + len);
    EXPECT_NE(DecodeError(b).find("truncated header"), std::string::npos) << len;
  }
  for (std::size_t len : {kModelHeaderSize, kModelHeaderSize + 10, good.size() / 2, good.size() - 1}) {
    const std::vector<std::uint8_t> b(good.begin(), good.begin() + len);
    EXPECT_NE(DecodeError(b).find("truncated body"), std::string::npos) << len;
  }
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_NE(DecodeError(longer).find("trailing bytes"), std::string::npos);
}

TEST(ModelFile, BadMagicAndVersion) {
  std::vector<std::uint8_t> b = Encode(SampleModel(), "f32");
  std::vector<std::uint8_t> magic = b;
  magic[3] = 'Y';
  EXPECT_NE(DecodeError(magic).find("bad magic"), std::string::npos);
  // The version is checked before the header CRC: a future header may not keep the CRC there.
  std::vector<std::uint8_t> version = b;
  version[8] = 4;
  EXPECT_NE(DecodeError(version).find("unknown version 4"), std::string::npos);
  version[8] = 0;
  EXPECT_NE(DecodeError(version).find("unknown version 0"), std::string::npos);
  EXPECT_EQ(b[8], 3);  // the writer's default version
  ModelWriteOptions o;
  o.version = 4;
  EXPECT_FALSE(o.Check().ok());
}

// A file built by hand from the documented layout, so the reader is tested against the text in
// model_file.h rather than against its own writer.
std::vector<std::uint8_t> Craft(const std::string& meta, const std::vector<std::uint8_t>& body,
                                std::uint32_t cells, std::uint32_t poses, std::uint8_t storage = 0,
                                std::uint16_t version = 1) {
  std::vector<std::uint8_t> f(kModelHeaderSize + meta.size() + body.size(), 0);
  auto put = [&](std::size_t at, auto v) { std::memcpy(f.data() + at, &v, sizeof v); };
  std::memcpy(f.data(), "ETEXMDL1", 8);
  put(8, version);
  put(10, std::uint16_t{0});
  put(12, std::uint32_t{64});
  put(16, storage);
  put(20, cells);
  put(24, poses);
  put(28, static_cast<std::uint32_t>(meta.size()));
  put(32, static_cast<std::uint64_t>(body.size()));
  put(40, static_cast<std::uint64_t>(body.size()));
  put(48, static_cast<std::uint64_t>(64 + meta.size() + body.size()));
  std::copy(meta.begin(), meta.end(), f.begin() + 64);
  std::copy(body.begin(), body.end(), f.begin() + 64 + static_cast<std::ptrdiff_t>(meta.size()));
  put(56, Crc32c(0, f.data() + 64, f.size() - 64));
  put(60, Crc32c(0, f.data(), 60));
  return f;
}

// One f32 cell record: id 9, M rows, D values, k vectors, per-texel mean, no extra.
std::vector<std::uint8_t> CellRecord(std::uint32_t M, std::uint32_t D, std::uint32_t k, std::size_t floats) {
  std::vector<std::uint8_t> b;
  auto put = [&](auto v) { const auto* p = reinterpret_cast<const std::uint8_t*>(&v); b.insert(b.end(), p, p + sizeof v); };
  for (std::uint32_t v : {9u, M, D, k, D, 0u}) put(v);
  for (std::uint32_t m = 0; m < M && m < 1000; ++m) put(m);
  for (std::size_t i = 0; i < floats; ++i) put(0.5f);
  return b;
}

TEST(ModelFile, HandCraftedFiles) {
  // Valid: M = 2, D = 3, k = 1 -> mean 3 + V 3 + G 2 floats.
  const Model ok = Decode(Craft("{}", CellRecord(2, 3, 1, 8), 1, 2));
  ASSERT_EQ(ok.cells.size(), 1u);
  EXPECT_EQ(ok.cells[0].cell_id, 9u);
  EXPECT_FLOAT_EQ(ok.cells[0].basis.V(2, 0), 0.5f);
  // k > D with a correct CRC.
  EXPECT_NE(DecodeError(Craft("{}", CellRecord(8, 3, 5, 3 + 15 + 40), 1, 8)).find("inconsistent sizes: k = 5 > D = 3"),
            std::string::npos);
  // M * k far beyond the bytes present: refused before anything is allocated.
  const std::string huge = DecodeError(Craft("{}", CellRecord(4000000, 4000000, 4000000, 0), 1, 4000000));
  EXPECT_NE(huge.find("inconsistent sizes: M = 4000000"), std::string::npos) << huge;
  // A cell count the body cannot hold.
  EXPECT_NE(DecodeError(Craft("{}", CellRecord(2, 3, 1, 8), 1000000, 2)).find("cells cannot fit"), std::string::npos);
  // A pose index beyond pose_count.
  EXPECT_NE(DecodeError(Craft("{}", CellRecord(2, 3, 1, 8), 1, 1)).find("pose index 1 >= pose_count 1"), std::string::npos);
  // Meta that is not a JSON object.
  EXPECT_NE(DecodeError(Craft("[1,", CellRecord(2, 3, 1, 8), 1, 2)).find("meta is not a JSON object"), std::string::npos);
  // Unknown storage mode.
  EXPECT_NE(DecodeError(Craft("{}", CellRecord(2, 3, 1, 8), 1, 2, 7)).find("unknown storage mode 7"), std::string::npos);
  // Bytes left after the last cell.
  EXPECT_NE(DecodeError(Craft("{}", CellRecord(2, 3, 1, 9), 1, 2)).find("after the last cell"), std::string::npos);
}

TEST(ModelFile, Version1QuantisedStillReads) {
  // v1, q8: M = 2, D = 3, k = 1, per-texel float mean, V and G as (offset, step) + u8 codes.
  std::vector<std::uint8_t> b;
  auto put = [&](auto v) { const auto* p = reinterpret_cast<const std::uint8_t*>(&v); b.insert(b.end(), p, p + sizeof v); };
  for (std::uint32_t v : {7u, 2u, 3u, 1u, 3u, 1u}) put(v);
  put(std::uint32_t{4});
  put(std::uint32_t{1});
  put(std::int32_t{-5});
  for (float v : {10.f, 20.f, 30.f}) put(v);
  put(-1.0f), put(0.5f);
  for (std::uint8_t c : {0, 2, 4}) put(c);
  put(2.0f), put(0.25f);
  for (std::uint8_t c : {4, 8}) put(c);
  const Model m = Decode(Craft("{}", b, 1, 5, 2, 1));
  ASSERT_EQ(m.cells.size(), 1u);
  EXPECT_EQ(m.cells[0].poses, (std::vector<std::uint32_t>{4, 1}));
  EXPECT_EQ(m.cells[0].extra, std::vector<std::int32_t>{-5});
  EXPECT_EQ(m.cells[0].basis.mean, (std::vector<float>{10, 20, 30}));
  EXPECT_FLOAT_EQ(m.cells[0].basis.V(2, 0), 1.0f);
  EXPECT_FLOAT_EQ(m.cells[0].basis.G(1, 0), 4.0f);
  EXPECT_EQ(ModelEncodingName(m.encoding), "q8-raw");
}

Model PoseModel(std::vector<std::vector<std::uint32_t>> pose_sets) {
  Model m;
  m.pose_count = 120;
  std::uint32_t id = 0;
  for (auto& poses : pose_sets) {
    ModelCell c;
    c.cell_id = id++;
    const int M = static_cast<int>(poses.size());
    c.basis = CompressCell(MakeSyntheticCell({.poses = M, .values = 21, .seed = id}), {}).basis;
    c.poses = std::move(poses);
    m.cells.push_back(std::move(c));
  }
  return m;
}

std::vector<std::uint32_t> Range(std::uint32_t a, std::uint32_t b) {
  std::vector<std::uint32_t> v;
  for (std::uint32_t p = a; p < b; ++p) v.push_back(p);
  return v;
}

TEST(ModelFile, PoseSetsOfEveryShapeRoundTrip) {
  std::vector<std::uint32_t> wrap = Range(0, 15), every3, shuffled = Range(30, 60);
  for (auto p : Range(100, 120)) wrap.push_back(p);
  for (std::uint32_t p = 1; p < 120; p += 3) every3.push_back(p);
  std::reverse(shuffled.begin(), shuffled.end());
  std::swap(shuffled[3], shuffled[20]);
  const Model m = PoseModel({Range(40, 100), wrap, every3, shuffled, {119}, Range(0, 120)});
  for (const char* quant : {"f32", "q16", "q8"}) {
    const Model r = Decode(Encode(m, quant));
    ASSERT_EQ(r.cells.size(), m.cells.size());
    for (std::size_t i = 0; i < m.cells.size(); ++i) EXPECT_EQ(r.cells[i].poses, m.cells[i].poses) << quant << " cell " << i;
  }
  // A contiguous arc costs a handful of bytes, not 4 per pose as in v1: compare the raw f32
  // body of the arc with the same poses out of order (kept as a varint list, 1 byte each).
  Model arc = PoseModel({Range(40, 100)}), list = arc;
  std::swap(list.cells[0].poses[0], list.cells[0].poses[1]);
  EXPECT_GE(Encode(list, "f32").size(), Encode(arc, "f32").size() + 50);
}

TEST(ModelFile, WiderMeanCodesAreCloser) {
  const Model m = SampleModel();
  ModelWriteOptions o;
  o.encoding = ParseModelEncoding("q8");
  const Model q8 = Decode(EncodeModel(m, o));
  o.mean_bits = 16;
  const Model q8m16 = Decode(EncodeModel(m, o));
  double e8 = 0, e16 = 0;
  for (std::size_t c = 0; c < m.cells.size(); ++c)
    for (std::size_t d = 0; d < m.cells[c].basis.mean.size(); ++d) {
      e8 = std::max<double>(e8, std::abs(m.cells[c].basis.mean[d] - q8.cells[c].basis.mean[d]));
      e16 = std::max<double>(e16, std::abs(m.cells[c].basis.mean[d] - q8m16.cells[c].basis.mean[d]));
    }
  EXPECT_GT(e8, 0.0);
  EXPECT_LT(e16, e8 / 50);
  o.g_bits = 12;
  EXPECT_FALSE(o.Check().ok());
}

// --quant-error: the RMS change of the synthesised values stays near the budget (the step
// analysis is an average, so allow 1.5x), while the file shrinks; a zero budget changes nothing.
TEST(ModelFile, QuantErrorBudgetHoldsAndSaves) {
  const Model m = SampleModel();
  ModelWriteOptions o;
  o.encoding = ParseModelEncoding("q8");
  o.zstd_level = 3;
  const std::vector<std::uint8_t> plain = EncodeModel(m, o);
  const Model q8 = Decode(plain);
  for (double budget : {0.5, 2.0}) {
    o.quant_error = budget;
    const std::vector<std::uint8_t> coarse = EncodeModel(m, o);
    const Model qe = Decode(coarse);
    EXPECT_LT(coarse.size(), plain.size()) << budget;
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      if (m.cells[c].basis.k() == 0) continue;
      const Eigen::MatrixXf R = Synthesize(m.cells[c].basis);
      const double rms8 = std::sqrt((Synthesize(q8.cells[c].basis) - R).squaredNorm() / R.size());
      const double rms = std::sqrt((Synthesize(qe.cells[c].basis) - R).squaredNorm() / R.size());
      // The mean's 8-bit rounding (at most half a level of its range / 255) comes on top.
      EXPECT_LT(rms, std::sqrt(std::pow(1.5 * budget, 2) + rms8 * rms8)) << "cell " << c << " budget " << budget;
    }
  }
  o.quant_error = 0;
  EXPECT_EQ(EncodeModel(m, o), plain);
  o.quant_error = -1;
  EXPECT_FALSE(o.Check().ok());
}

// A v2 record by hand from docs/model-format.md: varint sizes, pose code and data, then the
// mean (f32), V (q8, one delta column), G (q16, one plain column).
struct V2Record {
  std::vector<std::uint8_t> b;
  void u8(std::uint8_t v) { b.push_back(v); }
  void f32(float v) { const auto* p = reinterpret_cast<const std::uint8_t*>(&v); b.insert(b.end(), p, p + 4); }
  void var(std::uint64_t v) { for (; v >= 0x80; v >>= 7) u8(static_cast<std::uint8_t>(v | 0x80)); u8(static_cast<std::uint8_t>(v)); }
};

// cell 9, M = 3 (poses 2, 3, 4 as one run unless `poses` replaces it), D = 2, k = 1, no extra.
std::vector<std::uint8_t> RecordV2(const std::vector<std::uint8_t>& poses = {0, 1, 2, 2},
                                   std::uint8_t v_bits = 8, std::uint8_t v_mode = 1) {
  V2Record r;
  for (std::uint64_t v : {9, 3, 2, 1, 2, 0}) r.var(v);
  r.b.insert(r.b.end(), poses.begin(), poses.end());
  r.u8(0), r.f32(100), r.f32(50);                 // mean: float32
  r.u8(v_bits), r.f32(-1), r.f32(0.5f), r.u8(v_mode);  // V: codes 1, then +2 (zigzag 4) -> 1, 3
  r.u8(2), r.u8(4);
  r.u8(16), r.f32(0), r.f32(0.25f), r.u8(0);      // G: codes 1, 2, 300 as low plane then high plane
  for (std::uint8_t v : {1, 2, 44, 0, 0, 1}) r.u8(v);
  return r.b;
}

TEST(ModelFile, HandCraftedVersion2) {
  const Model m = Decode(Craft("{}", RecordV2(), 1, 6, 1, 2));
  ASSERT_EQ(m.cells.size(), 1u);
  const ModelCell& c = m.cells[0];
  EXPECT_EQ(c.cell_id, 9u);
  EXPECT_EQ(c.poses, (std::vector<std::uint32_t>{2, 3, 4}));
  EXPECT_EQ(c.basis.mean, (std::vector<float>{100, 50}));
  EXPECT_FLOAT_EQ(c.basis.V(0, 0), -0.5f);
  EXPECT_FLOAT_EQ(c.basis.V(1, 0), 0.5f);
  EXPECT_FLOAT_EQ(c.basis.G(0, 0), 0.25f);
  EXPECT_FLOAT_EQ(c.basis.G(2, 0), 75.0f);
  // The same poses as a bitmask (6 poses: one byte, bits 2..4) and as a list.
  EXPECT_EQ(Decode(Craft("{}", RecordV2({1, 0x1c}), 1, 6, 1, 2)).cells[0].poses, c.poses);
  EXPECT_EQ(Decode(Craft("{}", RecordV2({2, 4, 2, 3}), 1, 6, 1, 2)).cells[0].poses,
            (std::vector<std::uint32_t>{4, 2, 3}));

  auto err = [](const std::vector<std::uint8_t>& rec, std::uint32_t poses = 6) {
    return DecodeError(Craft("{}", rec, 1, poses, 1, 2));
  };
  EXPECT_NE(err(RecordV2({7})).find("unknown pose code 7"), std::string::npos);
  EXPECT_NE(err(RecordV2({0, 1, 4, 2})).find("beyond pose_count 6"), std::string::npos);
  EXPECT_NE(err(RecordV2({0, 1, 0, 1})).find("pose runs hold 2 poses, M = 3"), std::string::npos);
  EXPECT_NE(err(RecordV2({0, 2, 0, 1, 0, 1})).find("more than M = 3"), std::string::npos);
  EXPECT_NE(err(RecordV2({1, 0x0c})).find("pose bitmask holds 2 poses"), std::string::npos);
  EXPECT_NE(err(RecordV2({1, 0x1c}), 2).find("M = 3 distinct poses > pose_count 2"), std::string::npos);
  EXPECT_NE(err(RecordV2({1, 0x1c | 0x80})).find("pose 7 >= pose_count 6"), std::string::npos);
  EXPECT_NE(err(RecordV2({2, 4, 9, 3})).find("pose index 9 >= pose_count 6"), std::string::npos);
  EXPECT_NE(err(RecordV2({0, 1, 2, 2}, 12)).find("unknown code width 12"), std::string::npos);
  EXPECT_NE(err(RecordV2({0, 1, 2, 2}, 8, 5)).find("unknown column mode 5"), std::string::npos);
  // A varint that never ends, and sizes far beyond the body, refused before allocating.
  V2Record r;
  for (int i = 0; i < 11; ++i) r.u8(0xff);
  r.u8(0);
  EXPECT_NE(err(r.b).find("varint longer than 10 bytes"), std::string::npos);
  V2Record huge;
  for (std::uint64_t v : {9ull, 4000000000ull, 4000000000ull, 4000000000ull, 1ull, 0ull}) huge.var(v);
  huge.u8(2);
  EXPECT_NE(err(huge.b).find("inconsistent sizes: M = 4000000000"), std::string::npos) << err(huge.b);
  // A record cut short inside G's codes.
  std::vector<std::uint8_t> cut = RecordV2();
  cut.resize(cut.size() - 2);
  EXPECT_NE(err(cut).find("truncated body"), std::string::npos) << err(cut);
}

TEST(ModelFile, ZstdFailure) {
  // A quantised (zstd) file whose body is replaced by garbage of the same length, CRCs fixed.
  std::vector<std::uint8_t> b = Encode(SampleModel(), "q16");
  std::uint32_t meta_len;
  std::memcpy(&meta_len, b.data() + 28, 4);
  for (std::size_t i = 64 + meta_len; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 31);
  const std::uint32_t crc = Crc32c(0, b.data() + 64, b.size() - 64);
  std::memcpy(b.data() + 56, &crc, 4);
  const std::uint32_t hcrc = Crc32c(0, b.data(), 60);
  std::memcpy(b.data() + 60, &hcrc, 4);
  EXPECT_NE(DecodeError(b).find("zstd failure"), std::string::npos) << DecodeError(b);
}

// A v3 body by hand from docs/model-format.md: the five sections (records, column headers, mean
// codes, V codes, G codes), each led by its varint length. Two records:
//   cell 9: flags id delta + D, zigzag(9 - (-1) - 1) = 18, M 3, D 2, k 1, poses 2..4 as one
//     run; mean float32 (100, 50); V q8 step 0.5 (e 2032), offset -2, delta codes 1, +2 ->
//     -0.5, 0.5; G q16 step 0.25 (e 2016), offset 0, plain codes 1, 2, 300 -> 0.25, 0.5, 75;
//   cell 10: flags scalar mean only (id = 9 + 1, D = 2 and no extra as before), M 1, k 0, pose
//     list {5}; mean q8 step 1 (e 2048), offset 42, code 0 -> 42; V and G q8 with no columns.
struct V3Parts {
  V2Record s[5];
  std::vector<std::uint8_t> Body() const {
    V2Record b;
    for (const auto& p : s) b.var(p.b.size());
    for (const auto& p : s) b.b.insert(b.b.end(), p.b.begin(), p.b.end());
    return b.b;
  }
};
void U16(V2Record& r, std::uint16_t v) { r.u8(static_cast<std::uint8_t>(v)), r.u8(static_cast<std::uint8_t>(v >> 8)); }

V3Parts GoodV3() {
  V3Parts p;
  V2Record& rec = p.s[0];
  for (std::uint64_t v : {3, 18, 3, 2, 1}) rec.var(v);  // flags, id delta, M, D, k
  for (std::uint8_t v : {0, 1, 2, 2}) rec.u8(v);       // poses: one run from 2, length 3
  rec.u8(0), rec.u8(8), rec.u8(16);                    // widths of mean, V, G
  for (std::uint64_t v : {8, 1, 0}) rec.var(v);        // flags (scalar mean), M, k
  rec.u8(2), rec.u8(5);                                // poses: list {5}
  rec.u8(8), rec.u8(8), rec.u8(8);
  U16(p.s[1], 2032), p.s[1].var(3 << 2 | 1);           // V: zigzag(-2) = 3, delta
  U16(p.s[1], 2016), p.s[1].var(0);                    // G: offset 0, plain
  U16(p.s[1], 2048), p.s[1].var(84 << 2);              // cell 10's mean: zigzag(42) = 84
  p.s[2].f32(100), p.s[2].f32(50), p.s[2].u8(0);
  p.s[3].u8(2), p.s[3].u8(4);
  for (std::uint8_t v : {1, 2, 44, 0, 0, 1}) p.s[4].u8(v);
  return p;
}

std::string ErrV3(const V3Parts& p, std::uint32_t cells = 2) { return DecodeError(Craft("{}", p.Body(), cells, 6, 2, 3)); }

TEST(ModelFile, HandCraftedVersion3) {
  const Model m = Decode(Craft("{}", GoodV3().Body(), 2, 6, 2, 3));
  ASSERT_EQ(m.cells.size(), 2u);
  const ModelCell& c = m.cells[0];
  EXPECT_EQ(c.cell_id, 9u);
  EXPECT_EQ(c.poses, (std::vector<std::uint32_t>{2, 3, 4}));
  EXPECT_EQ(c.basis.mean, (std::vector<float>{100, 50}));
  EXPECT_EQ(c.basis.V(0, 0), -0.5f);
  EXPECT_EQ(c.basis.V(1, 0), 0.5f);
  EXPECT_EQ(c.basis.G(0, 0), 0.25f);
  EXPECT_EQ(c.basis.G(1, 0), 0.5f);
  EXPECT_EQ(c.basis.G(2, 0), 75.0f);
  const ModelCell& d = m.cells[1];
  EXPECT_EQ(d.cell_id, 10u);
  EXPECT_EQ(d.poses, std::vector<std::uint32_t>{5});
  EXPECT_EQ(d.basis.mean, std::vector<float>{42});
  EXPECT_EQ(d.basis.V.rows(), 2);
  EXPECT_EQ(d.basis.k(), 0);
  EXPECT_TRUE(d.extra.empty());
}

TEST(ModelFile, Version3CorruptionCases) {
  ASSERT_EQ(ErrV3(GoodV3()), "");
  auto expect = [](const V3Parts& p, const std::string& what, std::uint32_t cells = 2) {
    const std::string e = ErrV3(p, cells);
    EXPECT_NE(e.find(what), std::string::npos) << "want '" << what << "', got '" << e << "'";
  };
  // Truncation at every section: its last byte gone (the lengths still add up).
  const char* names[5] = {"records", "column headers", "mean codes", "V codes", "G codes"};
  for (int s = 0; s < 5; ++s) {
    V3Parts p = GoodV3();
    p.s[s].b.pop_back();
    const std::string e = ErrV3(p);
    EXPECT_NE(e.find(std::string("section ") + names[s]), std::string::npos) << e;
    EXPECT_TRUE(e.find("truncated body") != std::string::npos || e.find("inconsistent sizes") != std::string::npos) << e;
    // ... and one byte too many.
    p = GoodV3();
    p.s[s].u8(0);
    expect(p, std::string("bytes after the last cell in section ") + names[s]);
  }
  // A record cut inside a section: the first record's G codes only half there.
  {
    V3Parts p = GoodV3();
    p.s[4].b.resize(4);
    expect(p, "section G codes: truncated body: G needs 3 x 2 bytes");
  }
  // Section lengths that do not add up to the body, or a body shorter than its lengths.
  {
    std::vector<std::uint8_t> body = GoodV3().Body();
    body.push_back(0);
    EXPECT_NE(DecodeError(Craft("{}", body, 2, 6, 2, 3)).find("inconsistent sizes: sections hold"), std::string::npos);
    body.resize(3);
    EXPECT_NE(DecodeError(Craft("{}", body, 2, 6, 2, 3)).find("section length: value"), std::string::npos)
        << DecodeError(Craft("{}", body, 2, 6, 2, 3));
  }
  // Step code out of range, unknown column mode, offset varint too long or too large.
  {
    V3Parts p = GoodV3();
    p.s[1].b[0] = 0x00, p.s[1].b[1] = 0x10;  // 4096
    expect(p, "step code 4096 out of range");
    p = GoodV3();
    p.s[1].b[2] = 3 << 2 | 2;
    expect(p, "unknown column mode 2");
    p = GoodV3();
    V2Record bad;
    U16(bad, 2032);
    for (int i = 0; i < 11; ++i) bad.u8(0xff);
    bad.u8(0);
    p.s[1].b.erase(p.s[1].b.begin(), p.s[1].b.begin() + 3);
    p.s[1].b.insert(p.s[1].b.begin(), bad.b.begin(), bad.b.end());
    expect(p, "varint longer than 10 bytes");
    p = GoodV3();
    V2Record big;
    U16(big, 2032);
    big.var(std::uint64_t{1} << 50);  // offset 2^47 steps: beyond the 2^40 limit
    p.s[1].b.erase(p.s[1].b.begin(), p.s[1].b.begin() + 3);
    p.s[1].b.insert(p.s[1].b.begin(), big.b.begin(), big.b.end());
    expect(p, "exceeds");
  }
  // Record header: unknown flags, a bad varint, a cell id out of range, D taken from no record.
  {
    V3Parts p = GoodV3();
    p.s[0].b[0] = 3 | 16;
    expect(p, "unknown flags 19");
    p = GoodV3();
    p.s[0].b.insert(p.s[0].b.begin() + 1, 11, 0xff);
    expect(p, "varint longer than 10 bytes");
    p = GoodV3();
    p.s[0].b[1] = 21;  // zigzag -11: cell id -1 + 1 - 11
    expect(p, "cell id -11 out of range");
    p = GoodV3();
    p.s[0].b[0] = 1;  // no D on the first record: D = 0
    p.s[0].b.erase(p.s[0].b.begin() + 3);
    expect(p, "both must be >= 1");
    p = GoodV3();
    p.s[0].b[4] = 3;  // k = 3 > M = 3? no: k 3 > D 2
    expect(p, "inconsistent sizes: k = 3 > D = 2");
  }
  // Sizes far beyond the sections, refused before allocating; a cell count the records cannot hold.
  {
    V3Parts p = GoodV3();
    p.s[0] = V2Record{};
    for (std::uint64_t v : {3ull, 18ull, 4000000000ull, 4000000000ull, 4000000000ull}) p.s[0].var(v);
    p.s[0].u8(2);
    for (int i = 0; i < 8; ++i) p.s[0].u8(0);
    expect(p, "inconsistent sizes: M = 4000000000", 1);
    expect(GoodV3(), "cells cannot fit", 1000);
  }
  // Pose and width errors are those of v2 (shared code) and still reported.
  {
    V3Parts p = GoodV3();
    p.s[0].b[5] = 7;
    expect(p, "unknown pose code 7");
    p = GoodV3();
    p.s[0].b[10] = 12;
    expect(p, "V: unknown code width 12");
  }
}

// The writer's own v3 files: header sharing across records (ids that jump and repeat, as in a
// multi-light model; D and extra counts that change and return), the f32 fallback for columns off
// the step grid, and a smaller file than v2 for the same values.
TEST(ModelFile, Version3WriterRoundTrips) {
  Model m = PoseModel({Range(0, 30), Range(10, 40), Range(5, 25), Range(0, 30), Range(50, 80)});
  const std::uint32_t ids[] = {4, 5, 9, 4, 0};
  for (std::size_t i = 0; i < m.cells.size(); ++i) m.cells[i].cell_id = ids[i];
  m.cells[1].extra = {-7, 3};
  m.cells[2].extra = {1 << 30};
  m.cells[3].basis = CompressCell(MakeSyntheticCell({.poses = 30, .values = 33, .seed = 5}), {}).basis;
  // Tiny values: a step below the grid's 2^-128, so the writer keeps those arrays as float32.
  m.cells[4].basis.V *= 1e-36f;
  m.cells[4].basis.G *= 1e-5f;
  for (const char* quant : {"f32", "q16", "q8"}) {
    const Model r = Decode(Encode(m, quant, 3));
    ASSERT_EQ(r.cells.size(), m.cells.size());
    for (std::size_t i = 0; i < m.cells.size(); ++i) {
      EXPECT_EQ(r.cells[i].cell_id, ids[i]) << quant;
      EXPECT_EQ(r.cells[i].poses, m.cells[i].poses) << quant;
      EXPECT_EQ(r.cells[i].extra, m.cells[i].extra) << quant;
      EXPECT_EQ(r.cells[i].basis.V.rows(), m.cells[i].basis.V.rows()) << quant;
    }
    EXPECT_TRUE(r.cells[4].basis.V == m.cells[4].basis.V) << quant;
  }
  const Model s = SampleModel();
  for (const char* quant : {"q16", "q8"}) EXPECT_LT(Encode(s, quant, 3).size(), Encode(s, quant, 2).size()) << quant;
}

// With --quant-error the v3 step is the budget's rounded down to the grid, so the synthesised
// RMS error stays within the budget as in v2 (same 1.5x allowance as above); v2 files written
// and read by this build still decode to their values.
TEST(ModelFile, Version3KeepsTheBudgetAndVersion2StillReads) {
  const Model m = SampleModel();
  ModelWriteOptions o;
  o.encoding = ParseModelEncoding("q8");
  o.zstd_level = 3;
  o.quant_error = 1.0;
  int mean_budget_used = 0;  // v3 cells whose mean step the budget, not the width, set
  for (int version : {2, 3}) {
    o.version = version;
    const Model r = Decode(EncodeModel(m, o));
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      const CellBasis& a = m.cells[c].basis;
      const CellBasis& q = r.cells[c].basis;
      // The budget's share per column: 2k + 1 columns (G's, V's and the mean).
      const double sigma = o.quant_error / std::sqrt(2.0 * a.k() + 1.0);
      auto grid_floor = [](double s) { return std::exp2(std::floor(16 * std::log2(s) + 1e-9) / 16); };
      if (version == 3) {
        // The mean: within half of max(width step, its budget step sigma sqrt(12) on the grid).
        const double budget = sigma * std::sqrt(12.0);
        const float lo = *std::min_element(a.mean.begin(), a.mean.end());
        const float hi = *std::max_element(a.mean.begin(), a.mean.end());
        const double step = std::max(ColumnStep(lo, hi, 8, 3), grid_floor(budget));
        for (std::size_t i = 0; i < a.mean.size(); ++i)
          EXPECT_LE(std::abs(a.mean[i] - q.mean[i]), step / 2 * (1 + 1e-6) + 1e-6 * std::max(std::abs(lo), std::abs(hi)))
              << "mean " << i << ", cell " << c;
        if (hi > lo && grid_floor(budget) > ColumnStep(lo, hi, 8, 3)) {
          // The writer took the budget's step (a constant column stays exact): every decoded
          // value is a multiple of it.
          ++mean_budget_used;
          for (float v : q.mean) EXPECT_NEAR(v / step, std::round(v / step), 1e-3) << "mean, cell " << c;
        }
      }
      if (a.k() == 0) continue;
      if (version == 3) {
        // Per column: within half of max(width step, the budget step rounded down to the grid).
        for (Eigen::Index j = 0; j < a.k(); ++j)
          for (bool is_v : {true, false}) {
            const Eigen::VectorXf x = is_v ? a.V.col(j) : a.G.col(j), y = is_v ? q.V.col(j) : q.G.col(j);
            const double ms = a.G.col(j).cast<double>().squaredNorm() / a.rows();
            const double budget = is_v ? sigma * std::sqrt(12.0 / ms) : sigma * std::sqrt(12.0 * a.dims());
            const double step = std::max(ColumnStep(x.minCoeff(), x.maxCoeff(), 8, 3), grid_floor(budget));
            EXPECT_LE(step, std::max(ColumnStep(x.minCoeff(), x.maxCoeff(), 8, 3), budget));
            const double err = (x - y).cwiseAbs().maxCoeff();
            EXPECT_LE(err, step / 2 * (1 + 1e-6) + 1e-6 * x.cwiseAbs().maxCoeff()) << (is_v ? "V" : "G") << j << " cell " << c;
          }
      }
      const Eigen::MatrixXf R = Synthesize(m.cells[c].basis);
      const double rms = std::sqrt((Synthesize(r.cells[c].basis) - R).squaredNorm() / R.size());
      EXPECT_LT(rms, 1.5) << "v" << version << " cell " << c;
      EXPECT_GT(rms, 0.1) << "v" << version << " cell " << c;  // the budget is really used
    }
  }
  EXPECT_GT(mean_budget_used, 0);
}

}  // namespace
}  // namespace er
