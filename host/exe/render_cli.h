#pragma once
// The options etex synth and etex interp share: which mesh the model is drawn on, how the PNGs
// keep the background, and how many threads render.
#include <string>

#include <CLI/CLI.hpp>

#include "common/image_io.h"
#include "common/status.h"
#include "host/synth/render_view.h"

namespace er {

struct RenderCli {
  std::string mesh_path;           // empty: the mesh path recorded in the model
  std::string background = "black";  // black | transparent (RGBA PNG)
  int threads = 0;                 // 0: all cores

  void Add(CLI::App& app) {
    app.add_option("--background", background, "black | transparent (RGBA PNG)")
        ->check(CLI::IsMember({"black", "transparent"}))
        ->capture_default_str();
    app.add_option("--mesh", mesh_path, "the mesh (default: the path recorded in the model)");
    app.add_option("--threads", threads, "worker threads (0: all cores)");
  }
  Status Write(const std::string& path, const SynthImage& s) const {
    return background == "transparent" ? WritePngRgba(path, s.rgb, s.alpha) : WritePng(path, s.rgb);
  }
};

}  // namespace er
