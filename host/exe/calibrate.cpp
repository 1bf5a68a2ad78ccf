// etex calibrate --images DIR --board BOARD.json --out calibration.json [--json]
// etex calibrate --print-board BOARD.json --out board.svg
#include <cstdio>

#include "common/atomic_file.h"
#include "common/board_spec.h"
#include "host/calibrate/board_svg.h"
#include "host/calibrate/calibrate_images.h"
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

}  // namespace

int RunCalibrate(int argc, char** argv) {
  std::string images, board_file, print_board, out, log_level = "warn";
  bool json = false;
  IntrinsicsOptions o;
  CLI::App app{"Camera calibration from photos of a board (ChArUco or chessboard, described by a board file, "
               "docs/calibration.md). --images: detects the board in every image, leaves out those where it "
               "is not found (named, with the reason), fits the intrinsics and the 5-coefficient distortion "
               "(cv::calibrateCamera) and writes calibration.json (camera.intrinsics, residuals, provenance; "
               "no cam_from_table: photos do not say where the camera sits on the rig) and, next to it, "
               "<name>-residuals.png (corners with their reprojection errors x50). Refused (exit 1, nothing "
               "written) when fewer than --min-views views are usable or their tilts leave the focal length "
               "undetermined. --print-board: writes the board as an SVG at true scale instead.",
               "etex calibrate"};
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
  app.add_flag("--json", json, "print calibration.json on stdout instead of the summary");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (!print_board.empty()) {
    if (!images.empty() || !board_file.empty()) {
      std::fprintf(stderr, "etex calibrate: --print-board takes no --images or --board\n");
      return kExitUsage;
    }
    return PrintBoard(print_board, out);
  }
  if (images.empty() || board_file.empty()) {
    std::fprintf(stderr, "etex calibrate: needs --images DIR and --board BOARD.json (or --print-board BOARD.json)\n");
    return kExitUsage;
  }
  ThrowIfError(o.Check());
  BoardSpec b;
  ThrowIfError(LoadBoardSpec(board_file, b));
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
