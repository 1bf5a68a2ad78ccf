#pragma once
// A small simulated capture as a dataset folder the exports read: the cell tests' capture
// (tests/cells/sim_capture.h: 160x120 frames of the default object at the true poses, the
// true lens with its distortion) written as colour/NNNNNN.png, ground_truth/poses.json and
// ground_truth/mesh.ply, and, for the texture formats, a model compressed from it
// (etex/model.etex). Built once per test binary.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/poses.h"
#include "host/synth/compress_job.h"
#include "tests/cells/sim_capture.h"

namespace er::test {

struct ExportDataset {
  TempFolder tmp;
  std::string dir;  // the dataset folder
  const SimCapture* capture = nullptr;
  PosesFile poses;  // the truth, as written
};

inline const ExportDataset& SmallExportDataset(bool with_model) {
  static std::unique_ptr<ExportDataset> cached;
  static bool has_model = false;
  if (!cached) {
    auto d = std::make_unique<ExportDataset>();
    d->capture = &SmallSimCapture(8, 45.0);
    d->dir = d->tmp.path() + "/capture";
    std::filesystem::create_directories(d->dir + "/colour");
    std::filesystem::create_directories(d->dir + "/ground_truth");
    std::filesystem::create_directories(d->dir + "/etex");
    for (std::size_t i = 0; i < d->capture->frames.size(); ++i) {
      const CellFrame& c = d->capture->frames[i];
      FramePose f;
      f.seq = c.seq;
      char name[32];
      std::snprintf(name, sizeof name, "colour/%06llu.png", static_cast<unsigned long long>(c.seq));
      f.file = name;
      f.light_id = c.light_id;
      f.table_angle_deg = c.table_angle_deg;
      f.cam_from_world = c.cam_from_world;
      f.intrinsics = c.intrinsics;
      EXPECT_TRUE(WritePng(d->dir + "/" + f.file, d->capture->images[i]).ok());
      d->poses.frames.push_back(f);
    }
    EXPECT_TRUE(WritePoses(d->dir + "/ground_truth/poses.json", d->poses).ok());
    EXPECT_TRUE(WriteMeshPly(d->dir + "/ground_truth/mesh.ply", d->capture->scene->Mesh()).ok());
    cached = std::move(d);
  }
  if (with_model && !has_model) {
    CompressJobOptions o;
    o.out = cached->dir + "/etex/model.etex";
    o.cells.progress_every = 0;
    o.compress.threads = o.cells.threads = 2;
    o.evaluate = false;
    std::vector<CellFrame> frames = cached->capture->frames;
    for (std::size_t i = 0; i < frames.size(); ++i) frames[i].file = cached->poses.frames[i].file;
    RunCompressJob(cached->capture->scene->Mesh(), cached->dir + "/ground_truth/mesh.ply", frames,
                   [&](std::size_t i) { return cached->capture->images[i]; }, o);
    has_model = true;
  }
  return *cached;
}

// Runs a shell command, its output into `output`; returns its exit status.
inline int RunCommand(const std::string& command, std::string& output) {
  output.clear();
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) output.append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// True when `tool` is on the PATH. The tests that need one fail without it: scripts/deps
// installs them, and a test that passes without its reader has checked nothing.
inline bool HaveTool(const std::string& tool) {
  std::string out;
  return RunCommand("command -v " + tool, out) == 0;
}

}  // namespace er::test
