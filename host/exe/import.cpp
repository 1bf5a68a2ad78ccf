// etex import stanford-range|ply|obj FILES... [--angles DEG|?,...] [--axis X,Y,Z] --out DATASET
// etex import middlebury DIR --out DATASET
// etex import colmap DIR [--images IMAGES] --out DATASET
#include <cstdio>

#include "host/exe/commands.h"
#include "host/import/colmap_import.h"
#include "host/import/middlebury.h"
#include "host/import/scan_import.h"

namespace er {

int RunImport(int argc, char** argv) {
  std::string log_level = "info", angles, axis, view = "0,0,1";
  std::vector<std::string> files;
  std::string out, dir, images;
  CLI::App app{"Bring outside data into a new dataset folder that etex info accepts and the "
               "stages read: range scans and point clouds as a range pass (with table angles), "
               "Middlebury multi-view images or a COLMAP model with its images as a colour pass.",
               "etex import"};
  app.require_subcommand(1);
  auto scans_options = [&](CLI::App* sub) {
    sub->add_option("files", files, "the files, in table order (the first is the world frame)")
        ->required();
    sub->add_option("--angles", angles,
                    "table angle of each file, degrees, comma-separated, \"?\" for an unknown one "
                    "(\"0,45,?\"); unset: all unknown. Reconstruct registers the files without "
                    "an angle globally, and checks the given ones");
    sub->add_option("--axis", axis,
                    "the table's rotation axis (direction of table +z) in the files' frame, "
                    "\"X,Y,Z\"; unset: reconstruct estimates it");
    sub->add_option("--out", out, "the dataset folder to create")->required();
  };
  CLI::App* stanford = app.add_subcommand(
      "stanford-range", "Stanford range PLY files (range_grid), e.g. ../shared/data/bunny");
  scans_options(stanford);
  stanford->add_option("--view", view,
                       "direction from the object toward the parallel-ray scanner, \"X,Y,Z\"")
      ->capture_default_str();
  CLI::App* ply = app.add_subcommand("ply", "PLY point clouds or meshes");
  scans_options(ply);
  CLI::App* obj = app.add_subcommand("obj", "Wavefront OBJ point clouds or meshes");
  scans_options(obj);
  CLI::App* mb = app.add_subcommand("middlebury", "a Middlebury multi-view folder (*_par.txt)");
  mb->add_option("dir", dir, "the folder with the images and *_par.txt")->required();
  mb->add_option("--out", out, "the dataset folder to create")->required();
  CLI::App* colmap = app.add_subcommand(
      "colmap", "a COLMAP text model (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV cameras) and its images");
  colmap->add_option("dir", dir, "the model folder (cameras.txt, images.txt) or a project with sparse/0")->required();
  colmap->add_option("--images", images, "the images folder (default DIR/images, else the model folder)");
  colmap->add_option("--out", out, "the dataset folder to create")->required();
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;

  if (colmap->parsed()) {
    ImportColmap({dir, images, out});
    return kExitOk;
  }
  if (mb->parsed()) {
    ImportMiddlebury(dir, out);
    return kExitOk;
  }
  ScanImportOptions o;
  o.files = files;
  o.out = out;
  if (!angles.empty()) o.angles_deg = ParseAngleList(angles, "--angles");
  if (!axis.empty()) {
    const std::vector<double> a = ParseNumberList(axis, "--axis");
    if (a.size() != 3) throw Error("--axis needs 3 numbers, got " + std::to_string(a.size()));
    o.axis = Eigen::Vector3d(a[0], a[1], a[2]);
  }
  const std::vector<double> v = ParseNumberList(view, "--view");
  if (v.size() != 3) throw Error("--view needs 3 numbers, got " + std::to_string(v.size()));
  o.view_direction = Eigen::Vector3d(v[0], v[1], v[2]);
  if (stanford->parsed())
    ImportStanfordRange(o);
  else
    ImportPointClouds(o, ply->parsed() ? "ply" : "obj");
  return kExitOk;
}

}  // namespace er
