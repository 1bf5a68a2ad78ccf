#include "hal/sim/sim_camera.h"

#include <algorithm>
#include <cmath>

#include "common/log.h"
#include "hal/sim/sim_calibration.h"

namespace er::hal::sim {
namespace {

constexpr Nanos kFramePeriodNs = kNsPerSec / 30;  // the sensor streams at 30 fps

// The true lens at the configured size (scaled when it was given at another resolution of the
// same aspect).
Intrinsics RenderIntrinsics(const RigConfig& config, int width, int height) {
  return TrueCamera(config).Scaled(width, height);
}

}  // namespace

SimCamera::SimCamera(SimWorld& world) : world_(world) {
  const CameraConfig& c = world.config.camera;
  settings_.width = c.width;
  settings_.height = c.height;
  settings_.pixel_format = c.pixel_format;
  settings_.exposure_us = c.exposure_us;
  settings_.gain = c.gain;
  for (int i = 0; i < 3 && i < static_cast<int>(c.white_balance.size()); ++i)
    settings_.white_balance[i] = c.white_balance[i];
}

Status SimCamera::Configure(const CameraSettings& s) {
  const CameraConfig& c = world_.config.camera;
  const Intrinsics& k = TrueCamera(world_.config);
  if (s.width != c.width || s.height != c.height)
    return {Code::kUnsupported, "sim-camera: " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                                    " requested, the sensor is configured for " + std::to_string(c.width) +
                                    "x" + std::to_string(c.height)};
  if (std::abs(static_cast<double>(k.width) * s.height - static_cast<double>(k.height) * s.width) > 0.5)
    return {Code::kUnsupported, "sim-camera: the lens's " + std::to_string(k.width) + "x" +
                                    std::to_string(k.height) + " intrinsics do not scale to " +
                                    std::to_string(s.width) + "x" + std::to_string(s.height)};
  if (s.pixel_format != "RGB24")
    return {Code::kUnsupported, "sim-camera: pixel format " + s.pixel_format + " (only RGB24)"};
  if (!(s.exposure_us > 0) || !(s.gain > 0))
    return {Code::kInvalidArgument, "sim-camera: exposure and gain must be positive"};
  for (double g : s.white_balance)
    if (!(g > 0)) return {Code::kInvalidArgument, "sim-camera: white balance gains must be positive"};
  std::lock_guard lock(mu_);
  settings_ = s;
  return Status::Ok();
}

Status SimCamera::Start() {
  std::lock_guard lock(mu_);
  if (!world_.scene) return world_.scene_status.ok() ? Status(Code::kFault, "sim-camera: no scene")
                                                     : world_.scene_status.Prefixed("sim-camera");
  streaming_ = true;
  next_frame_ns_ = world_.clock.Now();
  return Status::Ok();
}

Status SimCamera::Stop() {
  std::lock_guard lock(mu_);
  streaming_ = false;
  return Status::Ok();
}

void SimCamera::InjectTimeouts(int n) {
  std::lock_guard lock(mu_);
  timeouts_to_inject_ = std::max(0, n);
}

Status SimCamera::Capture(CameraFrame& out, Nanos timeout) {
  std::lock_guard lock(mu_);
  if (!streaming_) return {Code::kInvalidArgument, "sim-camera: Capture before Start"};
  Clock& clock = world_.clock;
  if (timeouts_to_inject_ > 0) {
    --timeouts_to_inject_;
    clock.SleepFor(timeout);
    return {Code::kTimeout, "sim-camera: no frame in " + std::to_string(ToMs(timeout)) + " ms (injected)"};
  }
  // Exposure starts at the next frame slot of the free-running sensor.
  if (clock.Now() < next_frame_ns_) clock.SleepUntil(next_frame_ns_);
  const Nanos t = clock.Now();
  const RigConfig& config = world_.config;
  const double angle = world_.table.TrueAngleAt(t);
  const Pose3 table_from_world = TableFromWorld(angle);
  const Pose3 cam_from_table = TrueCamFromTable(config);

  RenderRequest req;
  req.cam_from_world = cam_from_table * table_from_world;
  req.table_from_world = table_from_world;
  req.intrinsics = RenderIntrinsics(config, settings_.width, settings_.height);
  for (const LightConfig& l : config.lights)
    if (world_.LightOn(l.id)) req.lights_on.push_back(l.id);
  std::vector<std::string> lasers_on;
  for (const SimConfig::Laser& l : config.sim.lasers) {
    SceneLaser laser;
    if (world_.LaserOn(l.line) && SceneLaserOf(config, l.line, laser)) {
      req.lasers_on.push_back(laser);
      lasers_on.push_back(l.line);
    }
  }
  req.setup = world_.setup.load();
  req.board_tilt = req.setup == Subject::kBoard ? world_.board_tilt.load() : -1;
  req.photometry = config.sim.photometry;
  req.noise_sigma = config.sim.camera_noise_sigma;
  req.noise_seed = config.sim.seed * 1000003u + static_cast<std::uint64_t>(sequence_);
  req.supersample = config.sim.supersample;
  const double nominal = config.camera.exposure_us * config.camera.gain;
  req.exposure_scale = nominal > 0 ? settings_.exposure_us * settings_.gain / nominal : 1.0;
  req.white_balance = settings_.white_balance;

  out.data = world_.scene->RenderColour(req);
  out.width = settings_.width;
  out.height = settings_.height;
  out.pixel_format = "RGB24";
  out.exposure_start_ns = t;
  out.sequence = sequence_++;
  out.exposure_us = settings_.exposure_us;
  out.gain = settings_.gain;
  out.white_balance = settings_.white_balance;

  truth_.push_back({{"sequence", out.sequence},
                    {"capture_ns", t},
                    {"table_angle_deg", angle},
                    {"cam_from_world", PoseToJson(req.cam_from_world)},
                    {"intrinsics", IntrinsicsToJson(req.intrinsics)},
                    {"lights_on", req.lights_on},
                    {"lasers_on", lasers_on},
                    {"board_tilt", req.board_tilt},
                    {"setup", SubjectName(req.setup)}});
  // The frame is delivered at the end of its exposure; the next one starts a period later.
  next_frame_ns_ = t + kFramePeriodNs;
  clock.SleepUntil(t + static_cast<Nanos>(settings_.exposure_us * 1e3));
  return Status::Ok();
}

std::vector<Attachment> SimCamera::Attachments() {
  std::lock_guard lock(mu_);
  std::vector<Attachment> out;
  if (world_.scene) out.push_back({"ground_truth/mesh.ply", MeshPlyBytes(world_.scene->Mesh())});
  const std::string json = nlohmann::json{{"frames", truth_}}.dump(1);
  out.push_back({"ground_truth/camera_truth.json", std::vector<std::uint8_t>(json.begin(), json.end())});
  return out;
}

}  // namespace er::hal::sim
