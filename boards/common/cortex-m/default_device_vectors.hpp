// A device vector table with every interrupt line on Default_Handler, for
// boards that use no device interrupt. A board's vectors.cpp defines it with
// its line count:
//   KIWI_DEFAULT_DEVICE_VECTORS(82)   // STM32F405, RM0090 table 61
#pragma once

#include "vectors.hpp"

namespace kiwi::cortex_m {

template <int IrqCount>
struct DeviceVectors {
  Handler irq[IrqCount];
};

template <int IrqCount>
constexpr DeviceVectors<IrqCount> default_device_vectors() {
  DeviceVectors<IrqCount> table{};
  for (auto& handler : table.irq) {
    handler = Default_Handler;
  }
  return table;
}

}  // namespace kiwi::cortex_m

// The linker script places .isr_vector.device right after the core vectors.
#define KIWI_DEFAULT_DEVICE_VECTORS(irq_count)                                                        \
  extern "C" {                                                                                        \
  extern const kiwi::cortex_m::DeviceVectors<irq_count> kiwi_device_vectors;                          \
  }                                                                                                   \
  __attribute__((section(".isr_vector.device"), used)) const kiwi::cortex_m::DeviceVectors<irq_count> \
      kiwi_device_vectors = kiwi::cortex_m::default_device_vectors<irq_count>()
