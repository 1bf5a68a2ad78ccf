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

std::vector<std::uint8_t> Encode(const Model& m, const std::string& quant) {
  ModelWriteOptions o;
  o.encoding = ParseModelEncoding(quant);
  o.zstd_level = 3;  // fast in tests; the level does not change what is decoded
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

void ExpectSameShape(const Model& a, const Model& b) {
  EXPECT_EQ(a.meta, b.meta);
  EXPECT_EQ(a.pose_count, b.pose_count);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    EXPECT_EQ(a.cells[i].cell_id, b.cells[i].cell_id);
    EXPECT_EQ(a.cells[i].poses, b.cells[i].poses);
    EXPECT_EQ(a.cells[i].extra, b.cells[i].extra);
    EXPECT_EQ(a.cells[i].basis.mean, b.cells[i].basis.mean);  // the mean is always float32
    EXPECT_EQ(a.cells[i].basis.V.rows(), b.cells[i].basis.V.rows());
    EXPECT_EQ(a.cells[i].basis.k(), b.cells[i].basis.k());
    EXPECT_EQ(a.cells[i].basis.G.rows(), b.cells[i].basis.G.rows());
  }
}

TEST(ModelFile, Float32RoundTripIsExact) {
  const Model m = SampleModel();
  for (const char* quant : {"f32", "f32z"}) {
    const Model r = Decode(Encode(m, quant));
    ExpectSameShape(m, r);
    EXPECT_EQ(ModelEncodingName(r.encoding), quant);
    for (std::size_t i = 0; i < m.cells.size(); ++i) {
      EXPECT_TRUE(m.cells[i].basis.V == r.cells[i].basis.V) << quant;
      EXPECT_TRUE(m.cells[i].basis.G == r.cells[i].basis.G) << quant;
    }
  }
}

// Per-column bound of the quantised modes, derived from how they are coded:
//   step s = fl((hi - lo) / L), L = 2^bits - 1, so s <= (hi - lo) / L * (1 + u), u = 2^-24;
//   code c = round((x - lo) / s) in double: |x - (lo + s c)| <= s / 2, or <= (hi - lo) u when
//   clamped to L (lo + L s >= hi - (hi - lo) u);
//   decoding lo + s c in double is exact to 2^-53 and rounds once to float: <= u (|lo| + |hi|).
double ColumnBound(float lo, float hi, int bits) {
  const double u = std::ldexp(1.0, -24), L = std::ldexp(1.0, bits) - 1;
  const double range = static_cast<double>(hi) - lo;
  return range / L * (1 + u) / 2 + range * u + u * (std::abs(lo) + std::abs(hi));
}

// Checks every value of A against its column's bound and returns per-column bounds (for the
// synthesis bound) and the largest error seen relative to half a step.
Eigen::VectorXd CheckQuantised(const Eigen::MatrixXf& A, const Eigen::MatrixXf& Q, int bits, double& worst_rel) {
  Eigen::VectorXd bounds(A.cols());
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    const float lo = A.col(j).minCoeff(), hi = A.col(j).maxCoeff();
    bounds(j) = ColumnBound(lo, hi, bits);
    const double half_step = (static_cast<double>(hi) - lo) / (std::ldexp(1.0, bits) - 1) / 2;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      const double err = std::abs(static_cast<double>(A(i, j)) - Q(i, j));
      EXPECT_LE(err, bounds(j)) << "bits " << bits << " (" << i << ", " << j << ")";
      if (half_step > 0) worst_rel = std::max(worst_rel, err / half_step);
    }
  }
  return bounds;
}

TEST(ModelFile, QuantisedRoundTripWithinDerivedBound) {
  const Model m = SampleModel();
  for (auto [quant, bits] : {std::pair{"q16", 16}, std::pair{"q8", 8}}) {
    const Model r = Decode(Encode(m, quant));
    ExpectSameShape(m, r);
    EXPECT_EQ(ModelEncodingName(r.encoding), quant);
    double worst_rel = 0;
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      const CellBasis& a = m.cells[c].basis;
      const CellBasis& q = r.cells[c].basis;
      const Eigen::VectorXd eV = CheckQuantised(a.V, q.V, bits, worst_rel);
      const Eigen::VectorXd eG = CheckQuantised(a.G, q.G, bits, worst_rel);
      // Synthesis: |dR_md| <= sum_j |dG_mj||V_dj| + |G_mj||dV_dj| + |dG_mj||dV_dj|, plus float
      // rounding of the two products (k terms of size |G||V|).
      const Eigen::MatrixXd absG = a.G.cast<double>().cwiseAbs(), absV = a.V.cast<double>().cwiseAbs();
      const Eigen::MatrixXd dG = Eigen::VectorXd::Ones(a.rows()) * eG.transpose();
      const Eigen::MatrixXd dV = Eigen::VectorXd::Ones(a.dims()) * eV.transpose();
      const Eigen::MatrixXd bound = dG * absV.transpose() + absG * dV.transpose() + dG * dV.transpose() +
                                    absG * absV.transpose() * 1e-6 + Eigen::MatrixXd::Constant(a.rows(), a.dims(), 1e-4);
      const Eigen::MatrixXd diff = (Synthesize(a) - Synthesize(q)).cast<double>().cwiseAbs();
      EXPECT_TRUE((diff.array() <= bound.array()).all()) << quant << " cell " << c;
    }
    // The codes really are quantised (errors reach a good part of half a step) but never past it.
    EXPECT_GT(worst_rel, 0.5) << quant;
    EXPECT_LE(worst_rel, 1.0 + 1e-3) << quant;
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
  ExpectSameShape(m, r);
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
  version[8] = 2;
  EXPECT_NE(DecodeError(version).find("unknown version 2"), std::string::npos);
}

// A file built by hand from the documented layout, so the reader is tested against the text in
// model_file.h rather than against its own writer.
std::vector<std::uint8_t> Craft(const std::string& meta, const std::vector<std::uint8_t>& body,
                                std::uint32_t cells, std::uint32_t poses, std::uint8_t storage = 0) {
  std::vector<std::uint8_t> f(kModelHeaderSize + meta.size() + body.size(), 0);
  auto put = [&](std::size_t at, auto v) { std::memcpy(f.data() + at, &v, sizeof v); };
  std::memcpy(f.data(), "ETEXMDL1", 8);
  put(8, std::uint16_t{1});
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

}  // namespace
}  // namespace er
