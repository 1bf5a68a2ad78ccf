// etex simplify MESH --triangles N --out OUT.ply [--json]: a coarser mesh for the appearance
// model (quadric edge collapse). Fewer, larger cells make the model smaller at some cost in
// error; compress takes the result as its --mesh.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "common/log.h"
#include "host/cells/mesh_simplify.h"
#include "host/exe/commands.h"

namespace er {

int RunSimplify(int argc, char** argv) {
  std::string in_path, out_path, log_level = "info";
  bool json = false, allow_non_manifold = false;
  SimplifyOptions o;
  CLI::App app{"Decimate a triangle mesh by quadric edge collapse (Open3D) for the appearance model: "
               "fewer, larger cells. Normals are recomputed; reflectance, colour and uv are dropped.",
               "etex simplify"};
  app.add_option("mesh", in_path, "triangle mesh (PLY)")->required()->check(CLI::ExistingFile);
  app.add_option("--triangles", o.triangles, "target triangle count (>= 4)")->required();
  app.add_option("--out", out_path, "the mesh to write (binary PLY)")->required();
  app.add_flag("--allow-non-manifold", allow_non_manifold,
               "write the result even when decimation pinched a manifold input");
  app.add_flag("--json", json, "print the counts as one JSON object");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  o.require_manifold = !allow_non_manifold;
  if (const Status st = o.Check(); !st.ok()) {
    std::fprintf(stderr, "etex simplify: --triangles: %s\n", st.message().c_str());
    return kExitUsage;
  }
  TriMesh mesh;
  ThrowIfError(ReadMeshPly(in_path, mesh));
  SimplifyReport rep;
  const TriMesh out = SimplifyMesh(mesh, o, &rep);
  ThrowIfError(WriteMeshPly(out_path, out));
  if (json) {
    const nlohmann::json j = {{"in_triangles", rep.in_triangles}, {"triangles", rep.out_triangles},
                              {"vertices", out.vertices.size()}, {"in_manifold", rep.in_manifold},
                              {"manifold", rep.out_manifold}, {"seconds", rep.seconds}, {"out", out_path}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%zu -> %zu triangles%s  %.2f s  %s\n", rep.in_triangles, rep.out_triangles,
                rep.out_manifold ? "" : " (not manifold)", rep.seconds, out_path.c_str());
  }
  return kExitOk;
}

}  // namespace er
