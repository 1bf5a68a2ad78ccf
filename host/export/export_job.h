#pragma once
// `etex export DATASET --format F --out DIR`: loads what the format's row asks for (mesh, poses,
// a texture baked from the model) and runs its writer.
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"
#include "host/export/export_formats.h"

namespace er {

struct ExportOptions {
  // The capture folder.
  std::string dataset;
  ExportFormat format = ExportFormat::kColmap;
  // Output folder (created).
  std::string out;
  // The mesh (PLY); "" = DATASET/etex/mesh.ply, else DATASET/ground_truth/mesh.ply; for the
  // texture formats "" = the mesh the model was cut from.
  std::string mesh;
  // The poses; "" = DATASET/etex/poses.json (etex align), else DATASET/ground_truth/poses.json.
  std::string poses;
  // The model a texture is baked from; "" = DATASET/etex/model.etex. Its mesh must be `mesh`
  // (the model records the mesh file's CRC).
  std::string model;
  // Texture: the table angle (degrees), the light (-1: the model's first) and the side (px).
  BakeOptions bake;

  Status Check() const;
  // The defaults filled in where the fields are empty.
  ExportOptions Resolved() const;
};

// Returns the writer's summary with the format, inputs and output folder. Throws er::Error.
nlohmann::json RunExport(const ExportOptions& options);

}  // namespace er
