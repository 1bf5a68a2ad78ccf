// Silhouettes against the backdrop on a simulated rig whose table is lit grey (no black
// background to threshold): a calibration capture of the empty table at the colour pass's stops,
// then a scan; each colour frame's silhouette against its backdrop, held against the true
// object's (the ground-truth mesh ray-cast at the frame's true pose). The object's shadow on the
// table must stay out of it.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/dataset.h"
#include "common/frame_photometry.h"
#include "common/json_reader.h"
#include "common/mesh.h"
#include "common/poses.h"
#include "common/raycast/ray_caster.h"
#include "host/hull/backdrop_silhouette.h"
#include "tests/support/small_sim_json.h"

namespace er {
namespace {

namespace fs = std::filesystem;
const std::string kEtex = std::string(ER_BIN_DIR) + "/etex";

int RunEtex(const std::string& cmd) {
  const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string OnlyDataset(const std::string& out) {
  for (const auto& e : fs::directory_iterator(out))
    if (e.is_directory() && e.path().filename() != "spool") return e.path().string();
  return "";
}

// The true object's silhouette: a pixel whose centre ray hits the true mesh.
Mask TrueSilhouette(const RayCaster& caster, const Intrinsics& k, const Pose3& cam_from_world) {
  Mask m;
  m.width = k.width;
  m.height = k.height;
  m.data.assign(static_cast<std::size_t>(k.width) * k.height, 0);
  const Pose3 world_from_cam = cam_from_world.inverse();
  const Eigen::Vector3f org = world_from_cam.translation().cast<float>();
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3f dir = (world_from_cam.linear() * k.Unproject(x + 0.5, y + 0.5)).normalized().cast<float>();
      m.data[static_cast<std::size_t>(y) * k.width + x] = caster.Intersect(org, dir, 0, 1e3f).hit ? 1 : 0;
    }
  return m;
}

TEST(BackdropSilhouette, MatchesTheTrueObjectOnALitTableWithoutItsShadow) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  char tmpl[] = "/tmp/er_backdrop_XXXXXX";
  const std::string root = mkdtemp(tmpl);
  nlohmann::json cfg = test::SmallSimRigJson();
  cfg["sim"]["table"] = {{"radius_m", 0.15}, {"albedo", 0.35}, {"lit", true}};
  cfg["sim"]["person"] = {"backdrop"};
  cfg["sim"]["supersample"] = 1;
  cfg["profiles"]["backdrop"] = {{"passes", {{{"pass", "calibration"}, {"subject", "backdrop"}, {"count", 4},
                                              {"step_deg", 90.0}, {"lights", {0}}}}}};
  cfg["profiles"]["scan"] = {{"passes", {{{"pass", "colour"}, {"count", 4}, {"step_deg", 90.0}, {"lights", {0}}}}}};
  std::ofstream(root + "/rig.json") << cfg.dump(1);
  ASSERT_EQ(RunEtex(kEtex + " demo --config " + root + "/rig.json --out " + root + "/cal --profile backdrop --clock virtual"), 0);
  ASSERT_EQ(RunEtex(kEtex + " demo --config " + root + "/rig.json --out " + root + "/scan --profile scan --clock virtual"), 0);
  const std::string scan = OnlyDataset(root + "/scan");
  const BackdropFrames backdrop(OnlyDataset(root + "/cal"));

  Dataset d;
  ASSERT_TRUE(OpenDataset(scan, d).ok());
  TriMesh mesh;
  ASSERT_TRUE(ReadMeshPly(scan + "/ground_truth/mesh.ply", mesh).ok());
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(mesh, caster).ok());
  PosesFile truth;
  ASSERT_TRUE(ReadPoses(scan + "/ground_truth/poses.json", truth).ok());
  std::map<std::uint64_t, const FramePose*> pose_of;
  for (const FramePose& p : truth.frames) pose_of[p.seq] = &p;
  int frames = 0;
  for (const FrameTag* t : d.Frames(Pass::kColour)) {
    ASSERT_TRUE(pose_of.count(t->seq));
    RgbImage img;
    ASSERT_TRUE(ReadPng(d.PathOf(*t), img).ok());
    const Mask want = TrueSilhouette(*caster, pose_of[t->seq]->intrinsics, pose_of[t->seq]->cam_from_world);
    const Mask got = BackdropSilhouette(img, backdrop.Nearest(t->light_id, t->commanded_angle_deg), BackdropOptions{});
    const Mask threshold = ExtractSilhouette(img, SilhouetteOptions{});
    const double iou = MaskIoU(got, want), iou_threshold = MaskIoU(threshold, want);
    // Where ours and the truth disagree more than a pixel from the true outline.
    const std::vector<float> sd = SignedDistance(want);
    int far_extra = 0, far_missing = 0;
    for (std::size_t i = 0; i < sd.size(); ++i) {
      if (got.data[i] && !want.data[i] && sd[i] > 1.5f) ++far_extra;
      if (!got.data[i] && want.data[i] && sd[i] < -1.5f) ++far_missing;
    }
    std::printf("frame %d: backdrop IoU %.4f (object %zu px, ours %zu; beyond 1.5 px of the outline %d extra, "
                "%d missing), threshold IoU %.4f\n",
                frames, iou, want.Count(), got.Count(), far_extra, far_missing, iou_threshold);
    // Measured 0.989 to 0.996; at 160 x 120 a pixel around the outline is 0.06 of IoU. The
    // shadow (extra pixels away from the outline) and dark parts of the object (missing ones)
    // must not be there at all.
    EXPECT_GE(iou, 0.98) << t->seq;
    EXPECT_EQ(far_extra, 0) << t->seq;
    EXPECT_EQ(far_missing, 0) << t->seq;
    EXPECT_LT(iou_threshold, iou) << "the lit table defeats a brightness threshold";
    ++frames;
  }
  EXPECT_EQ(frames, 4);
  fs::remove_all(root);
}

TEST(BackdropSilhouette, RefusesACaptureWithoutBackdropAndAFarStop) {
  char tmpl[] = "/tmp/er_backdrop_XXXXXX";
  const std::string root = mkdtemp(tmpl);
  nlohmann::json cfg = test::SmallSimRigJson();
  cfg["sim"]["person"] = {"backdrop"};
  cfg["sim"]["supersample"] = 1;
  cfg["profiles"]["backdrop"] = {{"passes", {{{"pass", "calibration"}, {"subject", "backdrop"}, {"count", 2},
                                              {"step_deg", 90.0}, {"lights", {0}}}}}};
  cfg["profiles"]["scan"] = {{"passes", {{{"pass", "colour"}, {"count", 1}, {"step_deg", 90.0}, {"lights", {0}}}}}};
  std::ofstream(root + "/rig.json") << cfg.dump(1);
  ASSERT_EQ(RunEtex(kEtex + " demo --config " + root + "/rig.json --out " + root + "/cal --profile backdrop --clock virtual"), 0);
  ASSERT_EQ(RunEtex(kEtex + " demo --config " + root + "/rig.json --out " + root + "/scan --profile scan --clock virtual"), 0);
  try {
    BackdropFrames none(OnlyDataset(root + "/scan"));
    ADD_FAILURE() << "a capture without backdrop frames was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no backdrop frames"), std::string::npos) << e.what();
  }
  const BackdropFrames backdrop(OnlyDataset(root + "/cal"));
  EXPECT_NO_THROW(backdrop.Nearest(0, 90.0));
  EXPECT_NO_THROW(backdrop.Nearest(0, 360.5));
  EXPECT_THROW(backdrop.Nearest(0, 45.0), Error);
  EXPECT_THROW(backdrop.Nearest(1, 0.0), Error);
  fs::remove_all(root);
}

}  // namespace
}  // namespace er
