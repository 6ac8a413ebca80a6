// Everything a board provides to the drive application.
#pragma once

#include "kiwi/hal/analog.hpp"
#include "kiwi/hal/can.hpp"
#include "kiwi/hal/console.hpp"
#include "kiwi/hal/driver_lines.hpp"
#include "kiwi/hal/encoder.hpp"
#include "kiwi/hal/pwm.hpp"
#include "kiwi/hal/storage.hpp"
#include "kiwi/hal/timing.hpp"
#include "kiwi/hal/watchdog.hpp"

namespace kiwi::hal {

struct Board {
  PwmOutput& pwm;
  QuadratureEncoders& encoders;
  AnalogInputs& analog;
  CanBus& can;
  MonotonicClock& clock;
  TickSource& tick;
  Watchdog& watchdog;
  FlashPages& flash;
  DriverLines& driver;
  Console& console;
};

// The parts the drive tick uses every period, by their own types: a board
// whose parts are final classes hands these to the application with its
// Board, and the tick calls them directly (no virtual call, inlined).
template <typename Pwm, typename Encoders, typename Analog, typename Clock, typename Watchdog,
          typename Driver>
struct TickParts {
  Pwm& pwm;
  Encoders& encoders;
  Analog& analog;
  Clock& clock;
  Watchdog& watchdog;
  Driver& driver;
};

}  // namespace kiwi::hal
