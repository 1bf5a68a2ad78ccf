#pragma once
// Loads any OBJ (tinyobjloader) with its diffuse texture as the scene's object.
#include <memory>
#include <string>

#include "common/mesh.h"
#include "common/status.h"
#include "hal/sim/scene_texture.h"

namespace er::hal::sim {

struct LoadedObject {
  TriMesh mesh;                              // world frame, normals, colours and reflectance
  std::unique_ptr<SurfaceTexture> texture;   // the same paint, looked up per hit
};

// OBJ files are y-up by convention: the object is turned so that its +y becomes the table's +z,
// scaled by `scale`, centred on the table axis and set down on z = 0. `texture_path` (PNG)
// overrides the material's map_Kd; "" uses the material's (relative to the OBJ's folder).
Status LoadObjObject(const std::string& obj_path, const std::string& texture_path, double scale,
                     LoadedObject& out);

}  // namespace er::hal::sim
