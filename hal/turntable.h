#pragma once
// The rotary table: a stepper on GPIO lines or a GRBL board. Angles are table degrees,
// counter-clockwise seen from above, 0 at home.
#include "common/clock.h"
#include "common/status.h"
#include "hal/device.h"

namespace er::hal {

class Turntable : public Device {
 public:
  virtual Status Enable(bool on) = 0;
  // Finds the home/index position and calls it 0; kUnsupported when the table has no sensor
  // (then the power-on position is 0).
  virtual Status Home() = 0;
  // Moves to the absolute angle and returns when the commanded motion is done (not settled).
  virtual Status MoveTo(double angle_deg) = 0;
  // Returns once the table has settled after the last move; `settled_ns` is when it did.
  virtual Status WaitSettled(Nanos& settled_ns) = 0;
  // Where the table says it is (step count, board position or encoder).
  virtual double MeasuredAngle() const = 0;
  // Stops at once (abort): no further steps.
  virtual void Halt() = 0;
  // Steps the table is known to have lost since it was opened (found by an index or encoder
  // check, and corrected); 0 when it cannot tell.
  virtual long long MissedSteps() const { return 0; }
};

}  // namespace er::hal
