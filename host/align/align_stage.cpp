#include "host/align/align_stage.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "common/frame_photometry.h"
#include "common/image_io.h"
#include "common/log.h"
#include "host/align/frame_sample.h"
#include "host/align/light_model.h"

namespace er {

AlignModel::AlignModel(TriMesh mesh, const AlignOptions& o, const std::string& name) : mesh_(std::move(mesh)) {
  if (mesh_.vertices.empty() || mesh_.faces.empty())
    throw Error("mesh " + name + " is empty (" + std::to_string(mesh_.vertices.size()) + " vertices, " +
                std::to_string(mesh_.faces.size()) + " faces): nothing to align to");
  ThrowIfError(mesh_.Validate(name));
  for (const Eigen::Vector3f& v : mesh_.vertices)
    if (!v.allFinite()) throw Error("mesh " + name + " has a vertex that is not finite");
  if (o.use_reflectance && mesh_.reflectance.empty())
    throw Error("mesh " + name +
                " has no per-vertex reflectance, which the alignment is asked to use (model property u); "
                "give a mesh with reflectance or turn it off (--no-reflectance)");
  if (mesh_.normals.empty()) {
    Log("align")->info("mesh {} has no normals: computing them from the faces", name);
    mesh_.ComputeNormals();
  }
  ThrowIfError(RayCaster::Create(mesh_, caster_));
  pool_ = std::make_unique<SurfacePool>(mesh_, *caster_, o.pool_points, o.seed);
  pool_->set_min_facing(o.min_facing);
  if (pool_->points().empty()) throw Error("mesh " + name + " has no surface area: nothing to align to");
}

const nlohmann::json& CalibrationRoot(const nlohmann::json& calibration) {
  return calibration.contains("calibration") ? calibration["calibration"] : calibration;
}

const nlohmann::json* CameraCalibrationJson(const nlohmann::json& calibration) {
  const nlohmann::json& c = CalibrationRoot(calibration);
  if (!c.is_object() || !c.contains("camera") || !c["camera"].is_object()) return nullptr;
  return &c["camera"];
}

void ReadCameraCalibration(const nlohmann::json& calibration, Intrinsics& k, Pose3& cam_from_table) {
  const nlohmann::json* camera = CameraCalibrationJson(calibration);
  if (!camera) throw Error("calibration.json: $.camera: expected the colour camera's calibration");
  const nlohmann::json& cam = *camera;
  if (!cam.contains("intrinsics")) throw Error("calibration.json: $.camera.intrinsics is missing");
  if (!cam.contains("cam_from_table")) throw Error("calibration.json: $.camera.cam_from_table is missing");
  ThrowIfError(IntrinsicsFromJson(cam["intrinsics"], k, "calibration.json: $.camera.intrinsics"));
  ThrowIfError(PoseFromJson(cam["cam_from_table"], cam_from_table, "calibration.json: $.camera.cam_from_table"));
}

std::shared_ptr<AlignImage> LoadAlignImage(const Dataset& ds, const FrameTag& t, const Intrinsics& k,
                                           const Photometry& photometry, const AlignOptions& o, const char* k_source) {
  const int channels = o.use_colour && o.estimator == AlignEstimator::kParzen ? 3 : 1;
  RgbImage img;
  ThrowIfError(ReadPng(ds.PathOf(t), img));
  if (img.width != k.width || img.height != k.height)
    throw Error("colour frame seq " + std::to_string(t.seq) + " (" + FrameFileName(t) + ") is " +
                std::to_string(img.width) + "x" + std::to_string(img.height) + " but " + k_source + " says " +
                std::to_string(k.width) + "x" + std::to_string(k.height));
  ThrowIfError(CorrectFrame(photometry, img).Prefixed(FrameFileName(t)));
  return std::make_shared<AlignImage>(img, channels, o.background_level);
}

std::vector<AlignInput> LoadAlignInputs(const Dataset& ds, const AlignOptions& o) {
  Intrinsics k;
  Pose3 cam_from_table;
  ReadCameraCalibration(ds.calibration, k, cam_from_table);
  const std::map<int, Vec3> lights = ReadLightCalibration(ds.calibration);
  Photometry photometry;
  ThrowIfError(DatasetPhotometry(ds, photometry));
  std::vector<AlignInput> out;
  for (const FrameTag* t : ds.Frames(Pass::kColour)) {
    AlignInput in;
    if (auto it = lights.find(t->light_id); it != lights.end()) in.light_table = it->second;
    in.frame.seq = t->seq;
    in.frame.file = FrameFileName(*t);
    in.frame.light_id = t->light_id;
    in.frame.table_angle_deg = t->measured_angle_deg;
    in.frame.intrinsics = k;
    in.frame.cam_from_world = cam_from_table * TableFromWorld(t->measured_angle_deg);
    if (!std::isfinite(t->measured_angle_deg) || !PoseFinite(in.frame.cam_from_world))
      throw Error("colour frame seq " + std::to_string(t->seq) + ": the initial pose is not finite");
    in.image = LoadAlignImage(ds, *t, k, photometry, o, "the calibration");
    out.push_back(std::move(in));
  }
  if (out.empty()) throw Error("the capture " + ds.dir + " has no colour frames to align");
  return out;
}

void CheckSeesModel(const AlignModel& model, const AlignInput& in, const AlignOptions& o) {
  const std::string who = "colour frame seq " + std::to_string(in.frame.seq) + " (" + in.frame.file + ")";
  if (!PoseFinite(in.frame.cam_from_world)) throw Error(who + ": the initial pose is not finite");
  const Intrinsics& k = in.frame.intrinsics;
  if (in.image->width() != k.width || in.image->height() != k.height)
    throw Error(who + ": the image size differs from the intrinsics");
  constexpr int kTries = 4000;
  const int seen = CountVisible(model.pool(), in.frame.cam_from_world, k, o, kTries, o.seed + in.frame.seq);
  // The least a frame that shows the model at all gives, scaled from the tries.
  const int need = std::max(o.min_visible, kTries / 200);
  if (seen < need)
    throw Error(who + ": the image does not see the model at its initial pose (" + std::to_string(seen) + " of " +
                std::to_string(kTries) + " model points visible, at least " + std::to_string(need) + " needed)");
  in.image->SetSmoothing(0);
  std::mt19937_64 rng(o.seed);
  const std::vector<double> sd = ImageSpread({&model.pool(), in.image.get(), k}, in.frame.cam_from_world, o, 400, rng);
  // ImageSpread floors at 0.02; a flat image sits on the floor in every channel.
  bool flat = true;
  for (double s : sd) flat = flat && s <= 0.0200001;
  if (flat) throw Error(who + ": the image is flat where the model projects: it does not see the model");
}

std::vector<AlignResult> AlignEachFrame(const AlignModel& model, const std::vector<AlignInput>& in,
                                        const AlignOptions& o) {
  std::vector<AlignResult> out(in.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex mu;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < in.size();) {
      try {
        // The light stands in the table frame: in the world at the frame's tagged angle.
        Vec3 light = Vec3::Zero();
        if (in[i].light_table) light = LightInWorld(*in[i].light_table, TableFromWorld(in[i].frame.table_angle_deg));
        out[i] = AlignFrame(model.pool(), *in[i].image, in[i].frame.intrinsics, in[i].frame.cam_from_world, o,
                            o.seed * 1000003ull + in[i].frame.seq, in[i].light_table ? &light : nullptr);
        Log("align")->debug("seq {}: MI {:.4f} -> {:.4f}, {} iterations, {:.2f} s", in[i].frame.seq,
                            out[i].mi_before, out[i].mi_after, out[i].iterations, out[i].seconds);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        next = in.size();
      }
    }
  };
  const int n = std::min<int>(o.threads, static_cast<int>(in.size()));
  std::vector<std::thread> threads;
  for (int t = 1; t < n; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

RigResult AlignWholeRig(const AlignModel& model, const std::vector<AlignInput>& in, const Pose3& cam_from_table,
                        const AlignOptions& o) {
  std::vector<RigFrame> frames;
  RigState st;
  st.cam_from_table = cam_from_table;
  for (const AlignInput& i : in) {
    frames.push_back({i.image.get(), i.frame.intrinsics, i.light_table});
    st.angle_deg.push_back(i.frame.table_angle_deg);
  }
  return AlignRig(model.pool(), frames, st, o, o.seed);
}

AlignOptions WithDatasetDefaults(const Dataset& ds, const AlignOptions& o) {
  AlignOptions r = o;
  const nlohmann::json& c = ds.capture;
  if (r.silhouette_level < 0 && c.is_object() && c.contains("import") && c["import"].is_object()) {
    const nlohmann::json& level = c["import"].value("object_level", nlohmann::json());
    if (!level.is_null()) {
      if (!level.is_number() || !(level.get<double>() >= 0 && level.get<double>() < 1))
        throw Error(ds.dir + "/capture.json: $.import.object_level must be a number in [0, 1)");
      r.silhouette_level = level.get<double>();
    }
  }
  return r;
}

PosesFile AlignDataset(const Dataset& ds, const AlignModel& model, const AlignOptions& o_in, const std::string& mesh_name) {
  const AlignOptions o = WithDatasetDefaults(ds, o_in);
  ThrowIfError(o.Check());
  std::vector<AlignInput> in = LoadAlignInputs(ds, o);
  for (const AlignInput& i : in) CheckSeesModel(model, i, o);
  nlohmann::json alignment = {{"mode", AlignModeName(o.mode)},
                              {"estimator", AlignEstimatorName(o.estimator)},
                              {"mesh", mesh_name},
                              {"properties", {{"reflectance", o.use_reflectance}, {"normal", o.use_normal},
                                              {"image", o.use_colour ? "rgb" : "intensity"},
                                              {"silhouette", o.UseSilhouette()}}},
                              {"seed", o.seed}};
  // What was made of the calibrated light (only when every frame's light is recorded).
  const bool light = o.estimator == AlignEstimator::kParzen &&
                     std::all_of(in.begin(), in.end(), [](const AlignInput& i) { return i.light_table.has_value(); });
  alignment["light"] = {{"known", light}, {"shadows", light && o.light_shadows}, {"shading", light && o.light_shading}};
  std::vector<AlignResult> results;
  if (o.mode == AlignMode::kRig) {
    Intrinsics k;
    Pose3 cam_from_table;
    ReadCameraCalibration(ds.calibration, k, cam_from_table);
    RigResult r = AlignWholeRig(model, in, cam_from_table, o);
    results = r.frames;
    alignment["rig"] = {{"cam_from_table", PoseToJson(r.state.cam_from_table)},
                        {"axis_from_world", PoseToJson(r.state.axis_from_world)},
                        {"iterations", r.iterations},
                        {"seconds", r.seconds},
                        {"converged", r.converged}};
    for (std::size_t i = 0; i < in.size(); ++i) in[i].frame.table_angle_deg = r.state.angle_deg[i];
  } else {
    results = AlignEachFrame(model, in, o);
  }
  PosesFile poses;
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const AlignResult& r = results[i];
    if (!PoseFinite(r.cam_from_world))
      throw Error("colour frame seq " + std::to_string(in[i].frame.seq) + ": the aligned pose is not finite",
                  Code::kFault);
    FramePose f = in[i].frame;
    frames.push_back({{"seq", f.seq},
                      {"initial_cam_from_world", PoseToJson(f.cam_from_world)},
                      {"mi_before", r.mi_before},
                      {"mi_after", r.mi_after},
                      {"iterations", r.iterations},
                      {"seconds", r.seconds},
                      {"converged", r.converged}});
    f.cam_from_world = r.cam_from_world;
    poses.frames.push_back(std::move(f));
  }
  alignment["frames"] = std::move(frames);
  poses.extra = {{"alignment", std::move(alignment)}};
  return poses;
}

}  // namespace er
