// MPS2 AN385 device interrupts (32 lines: UARTs, timers, GPIO, ...). None is
// used by the emulated board; every line points at Default_Handler.
#include "default_device_vectors.hpp"

KIWI_DEFAULT_DEVICE_VECTORS(32);
