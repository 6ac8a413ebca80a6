# ARM MPS2 AN385 (Cortex-M3, no FPU) under QEMU: the emulated boards' images,
# with the fixed-point controller in the closed loop.
include(${CMAKE_CURRENT_SOURCE_DIR}/../emulated/images.cmake)
kiwi_emulated_images(fixed)
