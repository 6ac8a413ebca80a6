// STM32F405 device interrupts (82 lines, RM0090 table 61). None is used by the
// emulated board yet; every line points at Default_Handler.
#include "default_device_vectors.hpp"

KIWI_DEFAULT_DEVICE_VECTORS(82);
