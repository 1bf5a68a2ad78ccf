#include "host/export/export_frames.h"

#include <filesystem>
#include <map>

#include "common/atomic_file.h"
#include "common/frame_photometry.h"
#include "common/image_io.h"

namespace er {
namespace fs = std::filesystem;
namespace {

bool Same(const Intrinsics& a, const Intrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 && a.p2 == b.p2 && a.k3 == b.k3;
}

}  // namespace

std::vector<std::string> ExportedImageNames(const PosesFile& poses) {
  std::vector<std::string> names;
  std::map<std::string, std::string> seen;
  for (const FramePose& f : poses.frames) {
    const std::string name = fs::path(f.file).filename().string();
    if (name.empty()) throw Error("frame " + std::to_string(f.seq) + ": no image file");
    if (auto [it, fresh] = seen.emplace(name, f.file); !fresh)
      throw Error("frames " + it->second + " and " + f.file + " would both be exported as " + name);
    names.push_back(name);
  }
  return names;
}

void CopyFrameImages(const std::string& dataset, const PosesFile& poses, const std::vector<std::string>& names,
                     const std::string& dir, const Photometry& photometry) {
  ThrowIfError(MakeDirs(dir));
  for (std::size_t i = 0; i < poses.frames.size(); ++i) {
    const std::string from = dataset + "/" + poses.frames[i].file;
    if (!photometry.IsIdentity()) {
      // As the other stages see it: the object's colours, not the camera's tone curve, colour
      // cast and vignetting (common/frame_photometry.h).
      RgbImage img;
      ThrowIfError(ReadPng(from, img));
      ThrowIfError(CorrectFrame(photometry, img).Prefixed(from));
      ThrowIfError(WritePng(dir + "/" + names[i], img));
      continue;
    }
    std::error_code ec;
    fs::copy_file(from, dir + "/" + names[i], fs::copy_options::overwrite_existing, ec);
    if (ec) throw Error(from + ": cannot copy the frame's image (" + ec.message() + ")", Code::kNotFound);
  }
}

std::vector<std::size_t> DistinctCameras(const PosesFile& poses, std::vector<Intrinsics>& cameras) {
  std::vector<std::size_t> index;
  for (const FramePose& f : poses.frames) {
    std::size_t c = 0;
    while (c < cameras.size() && !Same(cameras[c], f.intrinsics)) ++c;
    if (c == cameras.size()) cameras.push_back(f.intrinsics);
    index.push_back(c);
  }
  return index;
}

}  // namespace er
