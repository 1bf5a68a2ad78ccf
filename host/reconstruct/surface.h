#pragma once
// Merges registered scans into one closed surface: Poisson reconstruction of the merged cloud,
// trimmed where no scan supports it (and the cut closed again), decimated by quadric edge
// collapse, with per-vertex normals and reflectance transferred from the scans.
#include <vector>

#include "common/geometry.h"
#include "common/mesh.h"
#include "common/status.h"
#include "host/reconstruct/scan_cloud.h"

namespace er {

struct SurfaceOptions {
  // Voxel size the merged cloud is downsampled to before Poisson (metres; 0 = none).
  double voxel = 0.0007;
  // Poisson octree depth: 7 gives cells of about 1.4 mm on a 15 cm object, ample for a
  // 10 000-triangle result (8 is four times the work and no closer to the bunny reference).
  int poisson_depth = 7;
  // Poisson's bounding-cube scale (Open3D default 1.1).
  double poisson_scale = 1.1;
  // Support trim: vertices farther than trim_distance from every scan point are unsupported; a
  // connected unsupported region is cut away when it reaches beyond balloon_distance somewhere
  // (Poisson's balloon over an unseen side), and kept when it stays closer (a gap Poisson
  // bridged plausibly). Metres; trim_distance 0 = no support trim.
  double trim_distance = 0.004;
  double balloon_distance = 0.008;
  // The table plane the object rests on, in BuildSurface's world frame: height(x) =
  // floor.head<3>().dot(x) + floor(3) with a unit normal pointing up; NaN = unknown. The scans
  // never see the last millimetres above the table nor the contact face, so there Poisson's
  // surface is kept (vertices lower than floor_band count as supported) and whatever it puts
  // below the table is pressed onto the plane: the object's bottom is the table, not a cap
  // floating at the lowest scanned rim.
  Eigen::Vector4d floor{NAN, NAN, NAN, NAN};
  double floor_band = 0.01;  // metres
  // Also trim vertices whose Poisson density is below this quantile (0 = off).
  double trim_density_quantile = 0.0;
  // The holes trimming leaves are closed again by a fan per boundary loop (mesh_holes.h).
  // A closed 2-manifold is required: when trimming and filling do not give one, fall back to
  // the untrimmed (closed) Poisson surface.
  bool require_closed = true;
  // Re-solve Poisson with the caps sampled into the cloud, so the caps blend into the surface
  // instead of staying flat fans. Off: on the bunny it costs a second Poisson and moves the
  // reference p95 from 1.57 to 1.63 mm; fans that cut the surface are repaired below anyway.
  bool recap_poisson = false;
  // The surface keeps its largest connected piece, and every piece with at least this share of
  // its triangles (0: the largest alone). Profiles may see an object's part and not its joint
  // (the default sim object's ring tail), and Poisson then makes the part a piece of its own.
  double component_share = 0.0;
  // Quadric decimation target (triangles).
  int triangles = 10000;
  // Reflectance per vertex: inverse-distance mean of this many nearest scan points.
  int reflectance_neighbours = 4;
  // Test the final mesh for self-intersections (all pairs; for the watertight flag) and repair
  // those decimation made, up to this many rounds.
  bool check_self_intersection = true;
  int intersection_repairs = 3;
  // Worker threads for Poisson (0 = all cores).
  int threads = 0;

  Status Check() const;
};

struct SurfaceReport {
  std::size_t merged_points = 0;     // after downsampling
  std::size_t poisson_triangles = 0;
  std::size_t trimmed_vertices = 0;  // removed by the support/density trim
  std::size_t hole_loops = 0;        // boundary loops capped after the trim
  std::size_t repaired_loops = 0;    // loops capped after decimation (manifold / fold-over repair)
  std::size_t intersections_repaired = 0;  // intersecting triangle pairs cut out
  bool trim_kept = false;            // false: trimming was undone to keep the surface closed
  bool edge_manifold = false;        // of the final mesh
  bool vertex_manifold = false;
  bool watertight = false;          // only with check_self_intersection
  bool self_intersecting = false;
  std::size_t components = 0;        // connected pieces kept
  double seconds = 0.0;
};

// scans[i] in its own frame, world_from_scan[i] places it. Throws er::Error on bad input or
// when Poisson gives nothing.
TriMesh BuildSurface(const std::vector<ScanCloud>& scans, const std::vector<Pose3>& world_from_scan,
                     const SurfaceOptions& options, SurfaceReport* report = nullptr);

// Closedness checks of any mesh: Open3D's IsEdgeManifold (no boundary edges allowed),
// IsVertexManifold and, when asked (all pairs of triangles: seconds for 10k triangles),
// IsSelfIntersecting; watertight = all three good (Open3D's IsWatertight), false unless asked.
struct ManifoldCheck {
  bool edge_manifold = false;
  bool vertex_manifold = false;
  bool self_intersecting = false;
  bool watertight = false;
};
ManifoldCheck CheckManifold(const TriMesh& mesh, bool self_intersection = false);

}  // namespace er
