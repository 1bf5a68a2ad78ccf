#include "hal/drivers/gpio_light.h"

namespace er::hal {

Status GpioLight::Set(bool on, Nanos& switched_ns) {
  ER_RETURN_IF_ERROR(line_->Set(on).Prefixed("light " + line_->Name()));
  switched_ns = clock_.Now();
  on_ = on;
  return Status::Ok();
}

}  // namespace er::hal
