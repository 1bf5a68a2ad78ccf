#pragma once
// The scan sequencer: runs one profile of the rig-config over the HAL devices as an explicit
// state machine (idle, homing, moving, settling, capturing, done, aborted, fault), tags every
// frame and spools it through a SessionRecorder. It never waits on the host: spooling is all
// it does with a frame. Abort is an atomic flag, checked between steps and between retries.
#include <atomic>
#include <functional>
#include <string>

#include "common/clock.h"
#include "common/frame_tag.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "firmware/session.h"
#include "firmware/spool.h"
#include "hal/rig_devices.h"

namespace er {

// kWaiting: for the person (the button's LED on) to prop the calibration board and press the
// button; the sequencer reads the button itself then.
enum class ScanState { kIdle, kHoming, kMoving, kSettling, kCapturing, kWaiting, kDone, kAborted, kFault };
const char* ScanStateName(ScanState s);

struct SequencerOptions {
  int max_stale_frames = 16;       // stale frames (exposed before settle / light switch) per stop
  int max_camera_restarts = 3;     // camera timeouts per stop, each answered by Stop + Start
  double person_timeout_s = 1800;  // waiting this long for the button before a board tilt faults
  // The defaults, with max_stale_frames from camera.buffers (hal::StaleFrameLimit).
  static SequencerOptions FromConfig(const RigConfig& config);
  Status Check() const;
};

struct ScanResult {
  ScanState state = ScanState::kIdle;  // kDone, kAborted or kFault at the end
  std::string reason;                  // why it aborted or faulted; empty when done
  std::string session_id;
  FrameCounts frames;                  // spooled frames per pass
  int discarded_frames = 0;            // stale frames thrown away and captured again
  int camera_restarts = 0;
  long long missed_steps = 0;          // steps the table lost, found at the index and corrected
  std::uint64_t messages = 0;          // messages spooled in the session, start and end included

  // rigd's exit code (protocol.md): 0 done, 1 fault, 3 aborted.
  int ExitCode() const;
  // "session X complete: range 12, colour 120, calibration 0 frames; 3 discarded; ..."
  std::string Summary() const;
};

class Sequencer {
 public:
  // `clock` is the devices' clock (virtual in tests). `notify` is called after each spooled
  // message (the uplink's Notify). `abort` may be set from any thread at any time.
  Sequencer(const RigConfig& config, hal::RigDevices& devices, Clock& clock, Spool& spool,
            std::function<void()> notify, std::atomic<bool>& abort,
            SequencerOptions options = {});

  // Runs config.profiles[profile_name] to the end (or abort / fault). The profile must exist.
  ScanResult Run(const std::string& profile_name);

  ScanState state() const { return state_.load(); }
  // Called with each frame's tag once it is handed to the spool writer, in the sequencer's
  // thread (progress display; tests abort mid-scan). ScanResult::frames counts only the frames
  // that became durable.
  void SetFrameObserver(std::function<void(const FrameTag&)> fn) { on_frame_ = std::move(fn); }
  // Called on every state change, in the sequencer's thread (the status LED follows it).
  void SetStateObserver(std::function<void(ScanState)> fn) { on_state_ = std::move(fn); }

 private:
  void SetState(ScanState s);
  bool Aborted() const { return abort_.load(); }
  Status RunPasses(const ProfileConfig& profile, SessionRecorder& rec, ScanResult& result);
  Status RangePass(const PassConfig& pass, SessionRecorder& rec);
  // One run of the stops under one light; a calibration pass tags every frame with
  // `board_tilt` and, when `laser_frames`, also takes at each stop one frame with each laser
  // alone on.
  Status CameraPass(const PassConfig& pass, Pass kind, int light_id, int board_tilt,
                    bool laser_frames, SessionRecorder& rec, ScanResult& result);
  // A white-card pass under one light: at its first stop, `count` frames at each exposure.
  Status WhiteCardPass(const PassConfig& pass, int light_id, SessionRecorder& rec, ScanResult& result);
  // Lights the button's LED and waits for a short press (the person has set up `subject`: the
  // board propped at tilt `tilt`, the white card, the empty table); a long press aborts.
  Status WaitForPerson(Subject subject, int tilt);
  // The camera's settings from $.camera, with its exposure scaled by `exposure_factor`.
  hal::CameraSettings CameraSettingsOf(double exposure_factor) const;
  // One frame at this stop, exposed after `settled_ns` and `switched_ns`, tagged and spooled.
  Status StopFrame(Pass kind, int step, double angle, Nanos settled_ns, Nanos switched_ns,
                   FrameTag base, SessionRecorder& rec, ScanResult& result);
  // Moves to the stop and waits until settled; kAborted when the flag was set meanwhile.
  Status MoveAndSettle(double angle_deg, Nanos& settled_ns);
  // A frame exposed wholly after both `settled_ns` and `switched_ns`.
  Status CaptureFresh(Nanos settled_ns, Nanos switched_ns, hal::CameraFrame& frame,
                      ScanResult& result);
  Status SetLights(int on_id, Nanos& switched_ns);
  // Lights off, motor off; `halt` first stops the table where it is (abort, fault).
  void SafeState(bool halt);
  Status SpoolAttachments(SessionRecorder& rec);

  const RigConfig& config_;
  hal::RigDevices& dev_;
  Clock& clock_;
  Spool& spool_;
  std::function<void()> notify_;
  std::atomic<bool>& abort_;
  SequencerOptions options_;
  std::atomic<ScanState> state_{ScanState::kIdle};
  std::function<void(const FrameTag&)> on_frame_;
  std::function<void(ScanState)> on_state_;
};

}  // namespace er
