// etex calibrate DATASET --board BOARD.json --out calibration.json [--json]
// etex calibrate --images DIR --board BOARD.json --out calibration.json [--json]
// etex calibrate --print-board BOARD.json --out board.svg
// etex calibrate --check DATASET [--reference REF.json] [--json]
#include <cstdio>
#include <optional>

#include "common/atomic_file.h"
#include "common/board_spec.h"
#include "host/calibrate/board_svg.h"
#include "host/calibrate/calibrate_images.h"
#include "host/calibrate/calibrate_sweep.h"
#include "host/calibrate/scale_check.h"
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
  if (c.photometry_fitted) {
    const Photometry& p = c.photometry.photometry;
    std::printf("photometry: white balance R %.4f B %.4f (G 1), corners at %.1f %% of the centre's light, "
                "response from %d frames at %d exposures (%.4f rms)\n",
                p.white_balance[0], p.white_balance[2], 100 * p.Vignetting(0, 0), c.photometry.frames,
                c.photometry.exposures, c.photometry.response_rms);
  } else {
    std::printf("photometry: no white-card frames; the typed-in photometry is kept\n");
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

void PrintScaleCheck(const ScaleCheck& c) {
  std::printf("%d line-laser profiles, %d points above the table; sphere fit on %d inliers, rms %.4f mm\n",
              c.profiles, c.points, c.fit.inliers, c.fit.rms * 1e3);
  std::printf("centre %.2f mm from the table axis, %.2f mm above the table frame's origin\n", c.axis_distance_mm,
              c.fit.centre.z() * 1e3);
  for (const LaserSphere& l : c.lasers) {
    if (l.table_fitted)
      std::printf("  %s: table top at %+.3f mm on the axis, tilted %.3f deg (0 and 0 on a true calibration)\n",
                  l.laser.c_str(), l.table_height_mm, l.table_tilt_deg);
    else
      std::printf("  %s: table top not found as a plane, taken at z = 0\n", l.laser.c_str());
    if (l.note.empty())
      std::printf("  %s alone: %d points, diameter %.4f mm, rms %.4f mm, centre (%.3f, %.3f, %.3f) mm\n",
                  l.laser.c_str(), l.points, l.diameter_mm, l.rms_mm, l.centre.x() * 1e3, l.centre.y() * 1e3,
                  l.centre.z() * 1e3);
    else
      std::printf("  %s alone: %d points, no fit (%s)\n", l.laser.c_str(), l.points, l.note.c_str());
  }
  if (c.lasers.size() > 1)
    std::printf("the lasers' balls' centres %.3f mm apart (each laser draws its own ball when they disagree)\n",
                c.laser_centres_mm);
  if (!c.reference) {
    std::printf("diameter %.4f mm (no --reference: nothing to hold it against)\n", c.diameter_mm);
    return;
  }
  std::printf("diameter %.4f mm, reference %.4f mm: error %+.4f mm (%+.3f %%)\n", c.diameter_mm,
              c.reference->diameter_mm, c.error_mm, c.error_pct);
  if (c.within_target)
    std::printf("scale within %.2g %%: ok\n", c.target_pct);
  else
    std::printf("scale off by more than %.2g %%: recalibrate (docs/calibration.md, Checking the scale)\n",
                c.target_pct);
}

int CheckDataset(const std::string& dir, const std::string& reference_file, const ScaleCheckOptions& o, bool json) {
  std::optional<ReferenceObject> reference;
  if (!reference_file.empty()) {
    ReferenceObject r;
    ThrowIfError(LoadReferenceObject(reference_file, r));
    reference = r;
  }
  Dataset d;
  if (Status s = OpenDataset(dir, d, false); !s.ok()) throw Error(dir + ": " + s.message(), Code::kInvalidArgument);
  const ScaleCheck c = CheckScale(d, reference, o);
  if (json)
    std::printf("%s\n", c.ToJson().dump(2).c_str());
  else
    PrintScaleCheck(c);
  return kExitOk;
}

}  // namespace

int RunCalibrate(int argc, char** argv) {
  std::string dataset, images, board_file, print_board, out, check, reference, log_level = "warn";
  bool json = false;
  IntrinsicsOptions o;
  ScaleCheckOptions so;
  double table_margin_mm = so.table_margin_m * 1e3;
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
               "undetermined. --print-board: writes the board as an SVG at true scale instead. --check: measures "
               "a reference ball in a capture's line-laser range pass (profile check) with the calibration "
               "the capture ran with: the points more than --table-margin-mm above the table top (per laser, "
               "the plane of its points below 5 mm, so a calibration that lifts it is seen; z = 0 when there "
               "is none), "
               "a sphere fitted (algebraic, then Gauss-Newton rejecting points beyond 3 sigma), its "
               "diameter against --reference's, the fit's rms, the centre's distance from the table axis, "
               "and each laser's ball alone (lasers that disagree draw two); says recalibrate when the "
               "diameter is off by more than 0.1 % (still exit 0: it is a measurement). Exit 1 when the "
               "capture has no line-laser range pass or the fit fails; writes nothing.",
               "etex calibrate"};
  app.add_option("dataset", dataset, "capture folder with a calibration pass (etex demo --profile calibrate)");
  app.add_option("--images", images, "folder of board photos (png, jpg, tif, bmp), all of one size");
  app.add_option("--board", board_file, "board file (boards/*.json)");
  app.add_option("--print-board", print_board, "board file to draw as SVG into --out (no calibration)");
  app.add_option("--out", out, "calibration.json to write (DATASET, --images), or the SVG (--print-board)");
  app.add_option("--check", check, "capture folder with a line-laser range pass of a reference ball (profile check)");
  app.add_option("--reference", reference, "with --check: the ball's file (boards/reference-sphere-40mm.json)");
  app.add_option("--table-margin-mm", table_margin_mm,
                 "with --check: points at or below this height are the table top (or the ball's seat)")
      ->check(NonNegative())
      ->capture_default_str();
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
  app.add_flag("--json", json, "print calibration.json (--check: the measurement) on stdout instead of the summary");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  so.table_margin_m = table_margin_mm * 1e-3;
  if (!check.empty()) {
    if (!images.empty() || !board_file.empty() || !dataset.empty() || !print_board.empty() || !out.empty()) {
      std::fprintf(stderr, "etex calibrate: --check takes no DATASET, --images, --board, --print-board or --out\n");
      return kExitUsage;
    }
    ThrowIfError(so.Check());
    return CheckDataset(check, reference, so, json);
  }
  if (!reference.empty()) {
    std::fprintf(stderr, "etex calibrate: --reference goes with --check\n");
    return kExitUsage;
  }
  if (out.empty()) {
    std::fprintf(stderr, "etex calibrate: --out is required (except with --check)\n");
    return kExitUsage;
  }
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
