// etex calibrate DATASET --board BOARD.json --out calibration.json [--json]
// etex calibrate --images DIR --board BOARD.json --out calibration.json [--json]
// etex calibrate --print-board BOARD.json --out board.svg
#include <cstdio>

#include "common/atomic_file.h"
#include "common/board_spec.h"
#include "host/calibrate/board_svg.h"
#include "host/calibrate/calibrate_images.h"
#include "host/calibrate/calibrate_sweep.h"
#include "host/calibrate/sweep_truth.h"
#include "host/exe/commands.h"

namespace er {
namespace {

int PrintBoard(const std::string& board_file, const std::string& out) {
  BoardSpec b;
  ThrowIfError(LoadBoardSpec(board_file, b));
  ThrowIfError(WriteFileAtomic(out, BoardSvg(b, DrawBoard(b))));
  std::printf("%s: %s board, %d x %d squares of %g mm, at true scale (print at 100 %%)\n", out.c_str(),
              BoardTypeName(b.type), b.squares_x, b.squares_y, b.square_mm);
  return kExitOk;
}

void PrintSummary(const ImagesCalibration& c, const std::string& out, const std::string& png) {
  const IntrinsicsResult& r = c.intrinsics;
  const Intrinsics& k = r.camera;
  std::printf("%zu of %d images used; RMS %.3f px; coverage %.0f %% of a 16 x 12 grid; tilt spread %.1f deg\n",
              r.view_names.size(), c.images, r.rms_px, r.coverage * 100, r.tilt_spread_deg);
  std::printf("fx %.2f +- %.2f  fy %.2f +- %.2f  cx %.2f +- %.2f  cy %.2f +- %.2f (pixel centres at i + 0.5)\n", k.fx,
              r.std_dev[0], k.fy, r.std_dev[1], k.cx, r.std_dev[2], k.cy, r.std_dev[3]);
  std::printf("k1 %.5f  k2 %.5f  p1 %.6f  p2 %.6f  k3 %.5f\n", k.k1, k.k2, k.p1, k.p2, k.k3);
  for (std::size_t v = 0; v < r.view_names.size(); ++v)
    std::printf("  %-28s %3zu corners  rms %.3f px\n", r.view_names[v].c_str(), r.reprojected[v].size(),
                r.view_rms_px[v]);
  for (const LeftOutImage& l : c.left_out) std::printf("  left out %s: %s\n", l.image.c_str(), l.reason.c_str());
  std::printf("calibration: %s\npicture: %s\n", out.c_str(), png.c_str());
}

void PrintSweepSummary(const SweepCalibration& c, const std::string& out, const std::string& png) {
  const IntrinsicsResult& r = c.intrinsics;
  const Intrinsics& k = r.camera;
  std::printf("%zu board views of %d calibration frames; RMS %.3f px; coverage %.0f %% of a 16 x 12 grid\n",
              r.view_names.size(), c.frames, r.rms_px, r.coverage * 100);
  std::printf("fx %.2f +- %.2f  fy %.2f +- %.2f  cx %.2f +- %.2f  cy %.2f +- %.2f (pixel centres at i + 0.5)\n", k.fx,
              r.std_dev[0], k.fy, r.std_dev[1], k.cx, r.std_dev[2], k.cy, r.std_dev[3]);
  std::printf("k1 %.5f  k2 %.5f  p1 %.6f  p2 %.6f  k3 %.5f\n", k.k1, k.k2, k.p1, k.p2, k.k3);
  std::printf("table axis: corners off their circles %.3f mm, off their planes %.3f mm, angles %.3f deg rms\n",
              c.axis.circle_rms_mm, c.axis.plane_rms_mm, c.axis.angle_rms_deg);
  for (const LaserFit& l : c.lasers)
    std::printf("laser %s: %d frames, %d of %d points inliers, %.3f mm rms\n", l.line.c_str(), l.frames,
                l.plane.inliers, l.plane.points, l.plane.rms_mm);
  for (const LightResult& l : c.lights) {
    const Vec3& p = l.position_table;
    if (l.fitted)
      std::printf("light %d: at (%.4f, %.4f, %.4f) m (table frame), %d samples in %d views, %.4f rms (linear)\n",
                  l.id, p.x(), p.y(), p.z(), l.fit.samples, l.fit.views, l.fit.rms);
    else
      std::printf("light %d: typed-in (%.4f, %.4f, %.4f) m kept: %s\n", l.id, p.x(), p.y(), p.z(), l.note.c_str());
  }
  for (const LeftOutImage& l : c.left_out) std::printf("  left out %s: %s\n", l.image.c_str(), l.reason.c_str());
  std::printf("calibration: %s\npicture: %s\n", out.c_str(), png.c_str());
}

int CalibrateDataset(const std::string& dir, const BoardSpec& b, const IntrinsicsOptions& io, const std::string& out,
                     bool json) {
  Dataset d;
  if (Status s = OpenDataset(dir, d, false); !s.ok()) throw Error(dir + ": " + s.message(), Code::kInvalidArgument);
  SweepOptions o;
  o.intrinsics = io;
  ThrowIfError(o.Check());
  const SweepCalibration c = CalibrateFromDataset(d, b, o);
  const std::string png = WriteSweepCalibration(out, c);
  if (json) {
    nlohmann::json j = c.ToJson();
    // Not part of calibration.json: how far it is from a simulated rig's truth.
    if (nlohmann::json t = CompareWithTruth(d, c); !t.is_null()) j["truth"] = t;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    PrintSweepSummary(c, out, png);
  }
  return kExitOk;
}

}  // namespace

int RunCalibrate(int argc, char** argv) {
  std::string dataset, images, board_file, print_board, out, log_level = "warn";
  bool json = false;
  IntrinsicsOptions o;
  CLI::App app{"Camera calibration. DATASET: the whole rig from a capture's calibration pass (intrinsics from "
               "the laser-off board frames, the board's pose at every stop, the table axis and cam_from_table, "
               "each laser's plane; docs/calibration.md), written as calibration.json with residuals and "
               "provenance; --json also compares with a simulated capture's truth. Otherwise: from photos of a board (ChArUco or chessboard, described by a board file, "
               "docs/calibration.md). --images: detects the board in every image, leaves out those where it "
               "is not found (named, with the reason), fits the intrinsics and the 5-coefficient distortion "
               "(cv::calibrateCamera) and writes calibration.json (camera.intrinsics, residuals, provenance; "
               "no cam_from_table: photos do not say where the camera sits on the rig) and, next to it, "
               "<name>-residuals.png (corners with their reprojection errors x50). Refused (exit 1, nothing "
               "written) when fewer than --min-views views are usable or their tilts leave the focal length "
               "undetermined. --print-board: writes the board as an SVG at true scale instead.",
               "etex calibrate"};
  app.add_option("dataset", dataset, "capture folder with a calibration pass (etex demo --profile calibrate)");
  app.add_option("--images", images, "folder of board photos (png, jpg, tif, bmp), all of one size");
  app.add_option("--board", board_file, "board file (boards/*.json)");
  app.add_option("--print-board", print_board, "board file to draw as SVG into --out (no calibration)");
  app.add_option("--out", out, "calibration.json to write (--images), or the SVG (--print-board)")->required();
  app.add_option("--min-views", o.min_views, "usable views needed")->check(CLI::Range(3, 100000))->capture_default_str();
  app.add_option("--min-corners", o.min_corners, "corners a view needs to be used")
      ->check(CLI::Range(4, 100000))
      ->capture_default_str();
  app.add_option("--min-tilt-spread", o.min_tilt_spread_deg,
                 "degrees: the largest angle between two views' board normals must reach this")
      ->check(NonNegative())
      ->capture_default_str();
  app.add_option("--max-focal-std", o.max_focal_rel_std, "largest std dev of fx, fy as a share of fx (0.005: 0.5 %)")
      ->check(Positive())
      ->capture_default_str();
  app.add_flag("--fix-k3", o.fix_k3, "hold the distortion's k3 at 0 (corners only in the image's middle)");
  app.add_flag("--json", json, "print calibration.json on stdout instead of the summary");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (!print_board.empty()) {
    if (!images.empty() || !board_file.empty() || !dataset.empty()) {
      std::fprintf(stderr, "etex calibrate: --print-board takes no DATASET, --images or --board\n");
      return kExitUsage;
    }
    return PrintBoard(print_board, out);
  }
  if (images.empty() == dataset.empty() || board_file.empty()) {
    std::fprintf(stderr,
                 "etex calibrate: needs DATASET or --images DIR (one of them) and --board BOARD.json (or "
                 "--print-board BOARD.json)\n");
    return kExitUsage;
  }
  ThrowIfError(o.Check());
  BoardSpec b;
  ThrowIfError(LoadBoardSpec(board_file, b));
  if (!dataset.empty()) return CalibrateDataset(dataset, b, o, out, json);
  const ImagesCalibration c = CalibrateFromImages(images, b, o);
  const std::string png = WriteImagesCalibration(out, c);
  if (json) {
    std::printf("%s\n", c.ToJson().dump(2).c_str());
  } else {
    PrintSummary(c, out, png);
  }
  return kExitOk;
}

}  // namespace er
