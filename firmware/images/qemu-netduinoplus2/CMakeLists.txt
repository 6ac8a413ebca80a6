# Netduino Plus 2 (STM32F405, Cortex-M4F) under QEMU: the emulated boards'
# images, with the float controller in the closed loop.
include(${CMAKE_CURRENT_SOURCE_DIR}/../emulated/images.cmake)
kiwi_emulated_images(float)
