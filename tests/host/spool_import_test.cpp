// ImportSpool: a rig's spool folder on disk becomes the same dataset as the TCP path gives.
#include "host/receive/spool_import.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/dataset.h"
#include "common/wire.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
namespace fs = std::filesystem;
using testing::MakeCapture;
using testing::SyntheticCapture;
using testing::TempDir;

void WriteSpool(const SyntheticCapture& c, const std::string& spool) {
  const fs::path dir = fs::path(spool) / c.spec.session_id;
  fs::create_directories(dir);
  for (const Message& m : c.messages) {
    char name[32];
    std::snprintf(name, sizeof name, "%012llu.msg", static_cast<unsigned long long>(m.seq()));
    const std::vector<std::uint8_t> bytes = Encode(m);
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
}

TEST(SpoolImport, ASpoolBecomesACompleteDataset) {
  TempDir spool, out;
  const SyntheticCapture c = MakeCapture();
  WriteSpool(c, spool.path());
  SpoolImportResult r;
  ASSERT_TRUE(ImportSpool(spool.path(), out.path(), r).ok());
  EXPECT_TRUE(r.bad_files.empty());
  EXPECT_EQ(r.messages, c.messages.size());
  ASSERT_EQ(r.sessions_ended.size(), 1u);
  Dataset d;
  ASSERT_TRUE(OpenDataset(r.sessions_ended[0], d).ok());
  EXPECT_EQ(d.summary.status, "complete");
  EXPECT_TRUE(d.problems.empty());

  // Again: every message is a duplicate, nothing is written twice.
  SpoolImportResult again;
  ASSERT_TRUE(ImportSpool(spool.path(), out.path(), again).ok());
  EXPECT_EQ(again.duplicates, c.messages.size());
}

TEST(SpoolImport, ADamagedFileIsNamedAndTheRestStored) {
  TempDir spool, out;
  const SyntheticCapture c = MakeCapture();
  WriteSpool(c, spool.path());
  const fs::path victim = fs::path(spool.path()) / c.spec.session_id / "000000000002.msg";
  ASSERT_TRUE(fs::exists(victim));
  {
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x5a');  // a flipped byte: the CRC no longer matches
  }
  SpoolImportResult r;
  ASSERT_TRUE(ImportSpool(spool.path(), out.path(), r).ok());
  ASSERT_EQ(r.bad_files.size(), 1u);
  EXPECT_NE(r.bad_files[0].find("000000000002.msg"), std::string::npos) << r.bad_files[0];
  EXPECT_EQ(r.messages, c.messages.size() - 1);
}

TEST(SpoolImport, MissingFolderIsNotFound) {
  SpoolImportResult r;
  EXPECT_EQ(ImportSpool("/nonexistent/spool", "/tmp", r).code(), Code::kNotFound);
}

}  // namespace
}  // namespace er
