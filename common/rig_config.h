#pragma once
// The rig-config: what devices the rig has, how they are wired, its calibration, the scan
// profiles and where frames go. Loaded and validated once, at the boundary (LoadRigConfig);
// everything after that trusts it. The schema, key by key, is in rig-config/README.md.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/frame_tag.h"
#include "common/geometry.h"
#include "common/json_reader.h"
#include "common/photometry.h"
#include "common/status.h"

namespace er {

// A digital line: a GPIO line on a chip (libgpiod), or a line of the simulated chip.
struct LineConfig {
  std::string backend = "sim";  // "sim" | "gpiod"
  std::string chip = "sim0";    // gpiod: "gpiochip0" or "/dev/gpiochip0"; sim: any name
  int offset = -1;              // line offset on the chip; -1 when `line_name` is used
  std::string line_name;        // gpiod: find the line by its name instead of the offset
  std::string direction = "output";  // "output" | "input"
  bool active_low = false;
  std::string bias = "as-is";   // inputs: "as-is" | "pull-up" | "pull-down" | "disable"
};

struct TurntableConfig {
  std::string backend = "stepper";  // "stepper" (STEP/DIR/ENABLE lines) | "grbl" (serial board)
  // stepper
  std::string step_line = "step";
  std::string dir_line = "dir";
  std::string enable_line = "enable";
  std::string index_line;           // home/index sensor input; empty when the table has none
  int steps_per_rev = 200;          // full steps of the motor per motor revolution
  int microsteps = 16;
  double gear_ratio = 1.0;          // motor revolutions per table revolution
  double max_speed_dps = 60.0;      // table degrees per second
  double accel_dps2 = 120.0;        // table degrees per second squared
  double pulse_us = 5.0;            // STEP high time
  // grbl
  std::string port = "/dev/ttyUSB0";
  int baud = 115200;
  std::string axis = "X";
  double units_per_degree = 1.0;    // GRBL axis units per table degree
  bool homing = false;
  // both
  double settle_ms = 150.0;         // wait after the last step before the table counts as settled
  double timeout_ms = 30000.0;      // a move that takes longer is a fault
  // stepper: an index edge further than this from where the step count puts it means lost steps
  // (the count is then corrected to the index)
  double index_tolerance_deg = 0.05;
  // grbl: link timing (the "grbl" object of the turntable section)
  struct Grbl {
    double reply_timeout_ms = 1000.0; // a reply (ok, error, status) later than this counts as lost
    int retries = 3;                  // resends of one exchange before the board counts as gone
    double poll_ms = 50.0;            // status query period while the table moves
  };
  Grbl grbl;
};

struct CameraConfig {
  std::string backend = "sim";      // "sim" | "v4l2" | "libcamera"
  std::string device;               // v4l2: "/dev/video0"; libcamera: camera id; sim: unused
  int width = 640;
  int height = 480;
  std::string pixel_format = "RGB24";
  double exposure_us = 8000.0;      // fixed for a whole pass (the method needs it)
  double gain = 1.0;
  std::vector<double> white_balance{1.0, 1.0, 1.0};  // R, G, B gains, fixed for a pass
  double timeout_ms = 2000.0;       // a frame not delivered by then restarts the camera
  int buffers = 4;                  // v4l2/libcamera: frame buffers the driver streams into
  // v4l2/libcamera: a control the device lacks or cannot reach (exposure, gain, white balance)
  // is an error instead of a logged note
  bool strict_controls = false;
};

struct RangeScannerConfig {
  std::string backend = "sim";      // "sim" | "line-laser"
  int rows = 240;                   // grid rows of one range image
  int cols = 320;                   // grid columns
  // The lasers the scanner switches, lines of $.lines (outputs), in the order their range frames
  // are taken at each stop. "sim" switches the first; "line-laser" takes one profile per laser.
  std::vector<std::string> lasers{"laser"};
  // line-laser: "vertical" (the stripe runs down the image: one peak per image row) or
  // "horizontal" (one peak per image column)
  std::string stripe = "vertical";
  double peak_threshold = 20.0;     // line-laser: least on-minus-off difference (0-255) of a peak
  int peak_window = 3;              // line-laser: pixels either side of the maximum in the centroid
  // line-laser: peaks kept per image row (column), brightest first and more than 2 * peak_window
  // apart: a sheet lights two surfaces in one row where a part (a handle, a tail) stands in front
  // of another; with one peak a row the kept point jumps between the two from row to row, and
  // the thinner part's points go as outliers. 1..kMaxStripePeaks.
  int peaks_per_line = 2;
};

struct LightConfig {
  int id = 0;                       // the light id written into the tags
  std::string line;                 // the line that switches it
};

struct ButtonConfig {
  std::string line;                 // empty: the rig has no button (use rigd --scan)
  // The button's own LED: lit while the rig waits for the person to do what a pass needs (prop
  // the calibration board at its next tilt) and press the button; empty: none.
  std::string led_line;
  double debounce_ms = 30.0;
  double long_press_ms = 1500.0;    // held this long: abort
};

struct CalibrationConfig {
  Intrinsics camera;                // colour camera intrinsics
  Pose3 cam_from_table = Pose3::Identity();
  Intrinsics scanner;               // the range scanner's sampling grid as a pinhole
  Pose3 scanner_from_table = Pose3::Identity();
  // Each line laser's light plane in the camera frame, [nx, ny, nz, d] with n.X + d = 0 (metres);
  // empty when the rig has no line-laser scanner. `line` names the laser's line.
  struct Laser {
    std::string line;               // a line of $.range_scanner.lasers
    std::vector<double> plane_cam;  // [nx, ny, nz, d]
  };
  std::vector<Laser> lasers;
  // The calibrated laser on `line`; null when it has none.
  const Laser* FindLaser(const std::string& line) const;
  // Where the rig's lights are (a point light each), as measured on the rig: what the colour
  // alignment uses to model shading and cast shadows. Empty: no light is known.
  struct Light {
    int id = 0;                     // a light id of $.lights
    Vec3 position_table = Vec3::Zero();  // metres, table frame
  };
  std::vector<Light> lights;
  // The colour camera's response, white balance and vignetting (identity: an sRGB camera with
  // neither, as before it is calibrated).
  Photometry photometry;
  nlohmann::json ToJson() const;
};

struct PassConfig {
  std::string pass = "colour";      // "range" | "colour" | "calibration"
  int count = 120;                  // number of table stops
  double step_deg = 3.0;
  double start_deg = 0.0;
  std::vector<int> lights{0};       // colour passes: one pass per light id, in this order
  // calibration: the stops are run once per board tilt; before each the rig waits for the
  // person (button LED on, then a press). 0: no board changes, no wait.
  int board_tilts = 0;
  // calibration: what it images ("subject": "board", "white-card", "backdrop"). A white-card or
  // backdrop pass waits for the person once, before it starts.
  Subject subject = Subject::kBoard;
  // white-card: the exposures, as factors of $.camera.exposure_us, each taken `count` times at
  // the pass's first stop (a bracket from dark to clipped lets the host fit the response).
  std::vector<double> exposures{1.0};
};

struct ProfileConfig {
  std::vector<PassConfig> passes;
};

struct UplinkConfig {
  std::string host = "127.0.0.1";
  int port = 7700;
  std::string spool_dir = "/var/tmp/eigenrig/spool";
  int window = 16;                  // frames in flight before waiting for acks
  double reconnect_ms = 500.0;      // first retry delay; doubles up to 8x
  double ack_timeout_ms = 10000.0;  // no ack for this long: drop the connection and resend
};

// Settings only the simulated devices read; real backends ignore this section.
struct SimConfig {
  // "default" (the generated cat), "sphere" (a reference ball, hal/sim/sphere_object.h) or an
  // OBJ file path.
  std::string object = "default";
  std::string texture;              // PNG for the OBJ (optional)
  double object_scale = 1.0;        // an OBJ's scale so it fits the table; the sphere's diameter (metres)
  // Where the sphere's centre stands off the table axis (x, y in the table frame, mm): a ball set
  // down by hand is never exactly centred. Only the sphere reads it.
  std::vector<double> object_offset_mm{0.0, 0.0};
  struct Light {
    int id = 0;
    std::vector<double> position_table{0.6, -0.6, 0.8};  // metres, fixed frame
    double intensity = 1.0;
  };
  std::vector<Light> lights;
  // A line laser: a point source at `origin_table` fanning the plane `plane_table` (which
  // contains the origin) in the fixed frame; it lights what it sees while its line is on.
  struct Laser {
    std::string line;                         // a line of $.lines (output) that switches it
    std::vector<double> origin_table{0, 0, 0};  // metres
    std::vector<double> plane_table{1, 0, 0, 0};  // [nx, ny, nz, d], n.X + d = 0
    double power = 1.5;                       // linear irradiance mid-sheet, square on, at the table centre's range (falls as 1/range)
    double width_mm = 0.8;                    // the sheet's full width at half maximum
    std::vector<double> colour{1.0, 0.04, 0.02};  // relative RGB (a red laser)
  };
  std::vector<Laser> lasers;
  // The turntable's top: a disc at z = 0 of the fixed frame, centred on the axis.
  struct Table {
    double radius_m = 0.0;          // 0: no table top in the scene
    double albedo = 0.04;           // grey, matte
    // When false the disc receives laser light only: it stays black to the lights, as the
    // object's colour frames were rendered before the disc existed.
    bool lit = false;
  };
  Table table;
  // A calibration board a person props on the table (hal/sim/sim_board.h reads its pattern). It
  // is not in the scene until the rig asks for it: the button's LED ($.button.led_line) comes on
  // before each tilt of a calibration pass, and the simulated person then takes the object off,
  // props the board at the next tilt and presses the button.
  struct Board {
    std::string file;                 // a board description (JSON) ...
    nlohmann::json spec;              // ... or the same fields inline
    std::vector<double> tilts_deg{20.0, 45.0};  // back from upright, one per tilt
    double margin_mm = 10.0;          // the white border around the pattern
    double press_after_s = 5.0;       // the person presses the button this long after the LED
  };
  std::optional<Board> board;
  // What the simulated person sets up each time the button's LED asks, in order: the board
  // (at its next tilt), the white card, the empty table (backdrop). Past the end the last stays.
  // Empty: the board every time.
  std::vector<Subject> person;
  // The camera's photometry as the simulator renders it, which calibrating the photometry must
  // find: code = 255 f(V(r) * colour_gains[c] * exposure * light), with V the vignetting (centred
  // on the true principal point, r over the half-diagonal) and f the response. The defaults are
  // a flat, neutral sRGB camera.
  struct CameraPhotometry {
    enum class Response { kSrgb, kFilmic };
    std::vector<double> vignetting{0, 0, 0};    // V = 1 + v0 r^2 + v1 r^4 + v2 r^6
    std::vector<double> colour_gains{1, 1, 1};  // the sensor's R, G, B gains on a neutral surface
    // kFilmic: y = x^(1/gamma), f = (1 + shoulder) y / (y + shoulder), a tone curve with a soft
    // highlight roll-off as cameras' processing pipelines apply.
    Response response = Response::kSrgb;
    double gamma = 2.2;
    double shoulder = 2.0;
    double Encode(double linear) const;         // f, clamped to [0, 1]
  };
  CameraPhotometry photometry;
  double ambient = 0.08;
  double specular = 0.45;           // Blinn-Phong specular weight
  double shininess = 60.0;
  double camera_noise_sigma = 0.8;  // sensor noise, 0-255 scale
  int supersample = 2;              // rays per pixel along each axis
  double range_noise_m = 0.0002;    // range noise sigma at 1 m; grows with range squared
  int miss_step_every = 0;          // the table loses one step every N pulses (0: never)
  // Presses of $.button.line that nobody makes by hand: a simulated rig has no finger on it.
  struct ButtonPress {
    double at_s = 0.0;              // pressed this long after the devices open (device clock)
    double hold_s = 0.2;            // held this long (>= button.long_press_ms: a long press)
  };
  std::vector<ButtonPress> button_presses;
  // Mechanical errors default to a perfect rig; rig-config/sim.json (the demo rig) sets realistic ones.
  double backlash_deg = 0.0;        // table angle error that follows the direction of motion
  // Amplitude (degrees) of the table's once-per-turn run-out: true = a + e sin(a), so every
  // colour frame's tagged angle is off its true one by up to this much.
  double eccentricity_deg = 0.0;
  // The simulated rig's truth where it differs from the calibration, as a real rig's does: the
  // lens the camera really has (intrinsics and distortion) and the true poses. Absent, the
  // calibration is exact.
  std::optional<Intrinsics> true_camera;
  std::optional<Pose3> true_cam_from_table;
  std::optional<Pose3> true_scanner_from_table;
  std::uint64_t seed = 1;
};

struct RigConfig {
  std::string name = "rig";
  std::map<std::string, LineConfig> lines;
  TurntableConfig turntable;
  CameraConfig camera;
  RangeScannerConfig range_scanner;
  std::vector<LightConfig> lights;
  ButtonConfig button;
  std::string status_led_line;      // empty: no LED
  CalibrationConfig calibration;
  std::map<std::string, ProfileConfig> profiles;
  UplinkConfig uplink;
  SimConfig sim;
  nlohmann::json source;            // the JSON as loaded, to record with every capture
};

// $.sim.photometry on its own (the host compares a calibration with it).
void ReadSimPhotometry(JsonReader& r, SimConfig::CameraPhotometry& out);

// Parses and validates; every problem is reported with its JSON path. Unknown keys are errors.
Status ParseRigConfig(const nlohmann::json& j, RigConfig& out, const std::string& source_name);
Status LoadRigConfig(const std::string& path, RigConfig& out);

}  // namespace er
