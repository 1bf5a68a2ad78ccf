#include "host/align/eval_align.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <numeric>
#include <random>

#include "common/frame_photometry.h"
#include "common/image_io.h"
#include "common/log.h"
#include "common/mesh.h"
#include "common/poses.h"
#include "host/align/align_stage.h"
#include "host/align/pose_param.h"
#include "host/align/reprojection.h"

namespace er {

Status EvalAlignOptions::Check() const {
  auto bad = [](const std::string& w) { return Status(Code::kInvalidArgument, "eval-align options: " + w); };
  if (trials < 1) return bad("trials must be >= 1");
  if (bands.empty()) return bad("give at least one band");
  for (const auto& [lo, hi] : bands)
    if (!(lo > 0) || !(hi >= lo)) return bad("every band needs 0 < lo <= hi");
  if (modes.empty()) return bad("give at least one mode");
  if (!(success_px > 0)) return bad("success_px must be positive");
  if (rig_frames < 0) return bad("rig_frames must be >= 0");
  if (!(rig_angle_noise_deg >= 0)) return bad("rig_angle_noise_deg must be >= 0");
  return align.Check();
}

namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double a = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - a) + v[i + 1] * a : v[i];
}

struct BandStats {
  std::vector<double> start, final;
  double seconds = 0;
  int frames = 0;

  nlohmann::json ToJson(double success_px) const {
    const auto ok = std::count_if(final.begin(), final.end(), [&](double e) { return e < success_px; });
    return {{"frames", final.size()},
            {"success_rate", final.empty() ? 0.0 : double(ok) / final.size()},
            {"median_start_px", Quantile(start, 0.5)},
            {"median_final_px", Quantile(final, 0.5)},
            {"p90_final_px", Quantile(final, 0.9)},
            {"max_final_px", final.empty() ? 0.0 : *std::max_element(final.begin(), final.end())},
            {"seconds_per_frame", frames ? seconds / frames : 0.0}};
  }
};

// The colour frames of a capture without a rig calibration, each with its own intrinsics and
// (as initial pose, overwritten by the perturbation) its true pose.
std::vector<AlignInput> LoadInputsFromTruth(const Dataset& ds, const std::map<std::uint64_t, const FramePose*>& truth,
                                            const AlignOptions& o) {
  Photometry photometry;
  ThrowIfError(DatasetPhotometry(ds, photometry));
  std::vector<AlignInput> out;
  for (const FrameTag* t : ds.Frames(Pass::kColour)) {
    auto it = truth.find(t->seq);
    if (it == truth.end()) throw Error("ground truth has no pose for colour frame seq " + std::to_string(t->seq));
    AlignInput in;
    in.frame = *it->second;
    in.frame.file = FrameFileName(*t);
    in.frame.light_id = t->light_id;
    const Intrinsics& k = in.frame.intrinsics;
    in.image = LoadAlignImage(ds, *t, k, photometry, o, "ground_truth/poses.json");
    out.push_back(std::move(in));
  }
  if (out.empty()) throw Error("the capture " + ds.dir + " has no colour frames to align");
  return out;
}

// The seqs an imported capture marks as clean silhouettes ($.import.files[].good_silhouette).
std::set<std::uint64_t> GoodSilhouetteSeqs(const Dataset& ds) {
  std::set<std::uint64_t> good;
  const nlohmann::json& c = ds.capture;
  if (c.is_object() && c.contains("import") && c["import"].is_object() && c["import"].contains("files") &&
      c["import"]["files"].is_array())
    for (const nlohmann::json& f : c["import"]["files"])
      if (f.is_object() && f.value("good_silhouette", false) && f.contains("seq") && f["seq"].is_number_unsigned())
        good.insert(f["seq"].get<std::uint64_t>());
  return good;
}

// Keeps the views the options ask for; throws when none is left or an asked seq is not a colour frame.
void SelectViews(const Dataset& ds, const EvalAlignOptions& o, std::vector<AlignInput>& inputs) {
  std::set<std::uint64_t> keep(o.seqs.begin(), o.seqs.end());
  for (std::uint64_t s : keep)
    if (std::none_of(inputs.begin(), inputs.end(), [&](const AlignInput& in) { return in.frame.seq == s; }))
      throw Error("eval-align: seq " + std::to_string(s) + " is not a colour frame of " + ds.dir);
  std::set<std::uint64_t> good;
  if (o.good_views_only) {
    good = GoodSilhouetteSeqs(ds);
    if (good.empty())
      throw Error("eval-align: " + ds.dir + " marks no view as a good silhouette (capture.json $.import.files)");
  }
  std::vector<AlignInput> kept;
  for (AlignInput& in : inputs)
    if ((keep.empty() || keep.count(in.frame.seq)) && (!o.good_views_only || good.count(in.frame.seq)))
      kept.push_back(std::move(in));
  if (kept.empty()) throw Error("eval-align: no view of " + ds.dir + " is left to score");
  inputs = std::move(kept);
}

}  // namespace

bool HasRigCalibration(const Dataset& ds) {
  const nlohmann::json* camera = CameraCalibrationJson(ds.calibration);
  return camera && camera->contains("cam_from_table");
}

nlohmann::json EvaluateAlignment(const Dataset& ds, const EvalAlignOptions& o_in) {
  EvalAlignOptions o = o_in;
  o.align = WithDatasetDefaults(ds, o.align);
  ThrowIfError(o.Check());
  PosesFile truth;
  const std::string truth_path = ds.dir + "/ground_truth/poses.json";
  if (Status s = ReadPoses(truth_path, truth); !s.ok())
    throw Error("eval-align needs a capture with ground truth (" + truth_path + "): " + s.message());
  const std::string mesh_path = o.mesh.empty() ? ds.dir + "/ground_truth/mesh.ply" : o.mesh;
  if (o.mesh.empty() && !std::filesystem::exists(mesh_path))
    throw Error("eval-align: " + mesh_path + " does not exist: give the model with --mesh (for an imported "
                "capture, its silhouette hull: etex hull DATASET --out DIR, then --mesh DIR/mesh.ply)");
  // Without a rig calibration (an imported capture) there is no rig to solve for, and the
  // frames' intrinsics come from the truth file, one per view.
  const bool rig_calibration = HasRigCalibration(ds);
  if (!rig_calibration && std::count(o.modes.begin(), o.modes.end(), AlignMode::kRig))
    throw Error("eval-align: rig mode needs a rig calibration ($.camera.cam_from_table in " + ds.dir +
                "/calibration.json), which this capture does not have (an imported data set?); use --modes frame");
  TriMesh mesh;
  ThrowIfError(ReadMeshPly(mesh_path, mesh));
  const AlignModel model(std::move(mesh), o.align, mesh_path);
  std::map<std::uint64_t, const FramePose*> by_seq;
  for (const FramePose& f : truth.frames) by_seq[f.seq] = &f;
  std::vector<AlignInput> inputs =
      rig_calibration ? LoadAlignInputs(ds, o.align) : LoadInputsFromTruth(ds, by_seq, o.align);
  SelectViews(ds, o, inputs);
  std::vector<const FramePose*> truth_of;
  for (const AlignInput& in : inputs) {
    auto it = by_seq.find(in.frame.seq);
    if (it == by_seq.end()) throw Error("ground truth has no pose for colour frame seq " + std::to_string(in.frame.seq));
    truth_of.push_back(it->second);
  }
  // Every 4th vertex (at most ~5000) is plenty for an RMS.
  std::vector<Eigen::Vector3f> verts;
  const std::size_t stride = std::max<std::size_t>(1, model.mesh().vertices.size() / 5000);
  for (std::size_t i = 0; i < model.mesh().vertices.size(); i += stride) verts.push_back(model.mesh().vertices[i]);
  const Vec3 centre = model.pool().centre();
  const double radius = model.pool().radius();
  const int nf = static_cast<int>(inputs.size());

  // The light's uses apply only when every scored frame's light is recorded (and with EMMA).
  const bool light_known = o.align.estimator == AlignEstimator::kParzen && !inputs.empty() &&
                           std::all_of(inputs.begin(), inputs.end(), [](const AlignInput& in) { return in.light_table.has_value(); });
  // The silhouette term's use per mode scored (AlignOptions::UseSilhouette).
  nlohmann::json silhouette_by_mode = nlohmann::json::object();
  for (AlignMode m : o.modes) {
    AlignOptions ao = o.align;
    ao.mode = m;
    silhouette_by_mode[AlignModeName(m)] = ao.UseSilhouette();
  }
  nlohmann::json out = {{"capture", ds.dir},
                        {"mesh", mesh_path},
                        {"estimator", AlignEstimatorName(o.align.estimator)},
                        {"trials", o.trials},
                        {"success_px", o.success_px},
                        {"seed", o.seed},
                        {"truth", truth_path},
                        {"rig_calibration", rig_calibration},
                        {"properties", {{"reflectance", o.align.use_reflectance}, {"normal", o.align.use_normal},
                                        {"colour", o.align.use_colour},
                                        {"light_shadows", light_known && o.align.light_shadows},
                                        {"light_shading", light_known && o.align.light_shading},
                                        {"silhouette", silhouette_by_mode},
                                        {"silhouette_level", o.align.silhouette_level >= 0 ? o.align.silhouette_level
                                                                                           : o.align.background_level}}},
                        {"views", nlohmann::json::array()},
                        {"results", nlohmann::json::array()}};
  for (const AlignInput& in : inputs) out["views"].push_back(in.frame.seq);
  for (AlignMode mode : o.modes) {
    AlignOptions ao = o.align;
    ao.mode = mode;
    for (std::size_t b = 0; b < o.bands.size(); ++b) {
      const auto [lo, hi] = o.bands[b];
      std::mt19937_64 rng(o.seed * 7919ull + b * 104729ull + static_cast<int>(mode));
      std::uniform_real_distribution<double> band(lo, hi);
      BandStats st;
      if (mode == AlignMode::kFrame) {
        // Distinct frames per batch, so frames aligned at once never share an image.
        std::vector<int> perm(nf);
        std::iota(perm.begin(), perm.end(), 0);
        std::shuffle(perm.begin(), perm.end(), rng);
        for (int t0 = 0; t0 < o.trials; t0 += nf) {
          std::vector<AlignInput> batch;
          std::vector<int> which;
          for (int t = t0; t < std::min(o.trials, t0 + nf); ++t) {
            const int f = perm[t % nf];
            AlignInput in = inputs[f];
            const Pose3& truth_pose = truth_of[f]->cam_from_world;
            in.frame.cam_from_world =
                PerturbToRms(verts, truth_pose, in.frame.intrinsics, centre, radius, band(rng), rng);
            st.start.push_back(RmsReprojectionPx(verts, in.frame.cam_from_world, truth_pose, in.frame.intrinsics));
            batch.push_back(std::move(in));
            which.push_back(f);
          }
          const std::vector<AlignResult> res = AlignEachFrame(model, batch, ao);
          for (std::size_t i = 0; i < res.size(); ++i) {
            const double e = RmsReprojectionPx(verts, res[i].cam_from_world, truth_of[which[i]]->cam_from_world,
                                               batch[i].frame.intrinsics);
            st.final.push_back(e);
            st.seconds += res[i].seconds;
            ++st.frames;
            Log("align")->info("frame mode band {}-{} seq {}: {:.2f} px -> {:.3f} px ({} it, {:.2f} s)", lo, hi,
                               batch[i].frame.seq, st.start[st.start.size() - res.size() + i], e,
                               res[i].iterations, res[i].seconds);
          }
        }
      } else {
        std::vector<int> sel;
        const int want = o.rig_frames > 0 ? std::min(o.rig_frames, nf) : nf;
        for (int i = 0; i < want; ++i) sel.push_back(static_cast<int>(static_cast<long long>(i) * nf / want));
        const Pose3 true_c = truth_of[sel[0]]->cam_from_world * TableFromWorld(truth_of[sel[0]]->table_angle_deg).inverse();
        std::normal_distribution<double> gauss(0.0, 1.0);
        for (int t = 0; t < o.trials; ++t) {
          std::vector<AlignInput> rig;
          for (int f : sel) {
            AlignInput in = inputs[f];
            in.frame.table_angle_deg = truth_of[f]->table_angle_deg + o.rig_angle_noise_deg * gauss(rng);
            rig.push_back(std::move(in));
          }
          // One random rigid move of the camera, scaled so the pooled RMS over the frames hits the target.
          Vec6 dir;
          for (int i = 0; i < 6; ++i) dir[i] = gauss(rng);
          dir.normalize();
          const Intrinsics& k = rig[0].frame.intrinsics;
          Vec3 axis_c = centre;
          axis_c.x() = axis_c.y() = 0;
          const Vec3 c_cam = true_c * axis_c;
          const PixelScales ps = ScalesFor(c_cam.z(), radius, k);
          auto pooled = [&](const Pose3& c) {
            double s2 = 0;
            for (std::size_t i = 0; i < rig.size(); ++i) {
              const double e = RmsReprojectionPx(verts, c * TableFromWorld(rig[i].frame.table_angle_deg),
                                                 truth_of[sel[i]]->cam_from_world, k);
              s2 += e * e;
            }
            return std::sqrt(s2 / rig.size());
          };
          const double target = band(rng);
          double s_lo = 0, s_hi = target;
          while (pooled(ApplyLocal(true_c, c_cam, s_hi * dir, ps)) < target && s_hi < 1e5) s_hi *= 2;
          for (int i = 0; i < 40; ++i) {
            const double mid = 0.5 * (s_lo + s_hi);
            (pooled(ApplyLocal(true_c, c_cam, mid * dir, ps)) < target ? s_lo : s_hi) = mid;
          }
          const Pose3 c0 = ApplyLocal(true_c, c_cam, 0.5 * (s_lo + s_hi) * dir, ps);
          for (std::size_t i = 0; i < rig.size(); ++i)
            st.start.push_back(RmsReprojectionPx(verts, c0 * TableFromWorld(rig[i].frame.table_angle_deg),
                                                 truth_of[sel[i]]->cam_from_world, k));
          const RigResult r = AlignWholeRig(model, rig, c0, ao);
          double worst = 0;
          for (std::size_t i = 0; i < rig.size(); ++i) {
            const double e = RmsReprojectionPx(verts, r.frames[i].cam_from_world, truth_of[sel[i]]->cam_from_world, k);
            st.final.push_back(e);
            worst = std::max(worst, e);
          }
          st.seconds += r.seconds;
          st.frames += static_cast<int>(rig.size());
          Log("align")->info("rig mode band {}-{} trial {}: pooled start {:.2f} px, worst final {:.3f} px, {:.1f} s",
                             lo, hi, t, target, worst, r.seconds);
        }
      }
      nlohmann::json j = st.ToJson(o.success_px);
      j["band_px"] = {lo, hi};
      j["mode"] = AlignModeName(mode);
      j["trials"] = o.trials;
      out["results"].push_back(std::move(j));
    }
  }
  return out;
}

}  // namespace er
