#pragma once
// The simulated colour camera: renders the scene at the table's true angle at the start of
// exposure (so a frame taken before the table settled shows it), with the lights that are on,
// and records the true pose of every frame as ground truth.
#include <map>
#include <mutex>

#include "hal/camera.h"
#include "hal/sim/sim_world.h"

namespace er::hal::sim {

class SimCamera final : public Camera {
 public:
  explicit SimCamera(SimWorld& world);
  std::string Name() const override { return "sim-camera"; }
  Status Configure(const CameraSettings& settings) override;
  Status Start() override;
  Status Stop() override;
  Status Capture(CameraFrame& out, Nanos timeout) override;
  // ground_truth/mesh.ply and ground_truth/camera_truth.json:
  //   {"frames": [{"capture_ns", "table_angle_deg", "cam_from_world", "intrinsics",
  //                "lights_on", "lasers_on", "board_tilt", "setup"}]} (board_tilt -1: no board;
  //   else world_from_board is hal/sim/sim_board.h's WorldFromBoard at sim.board.tilts_deg[i])
  std::vector<Attachment> Attachments() override;

  // Makes the next n Capture() calls time out (tests: a camera that hangs).
  void InjectTimeouts(int n);

 private:
  SimWorld& world_;
  CameraSettings settings_;
  bool streaming_ = false;
  std::int64_t sequence_ = 0;
  Nanos next_frame_ns_ = 0;
  int timeouts_to_inject_ = 0;
  std::mutex mu_;
  nlohmann::json truth_ = nlohmann::json::array();
};

}  // namespace er::hal::sim
