# CPU and FPU of the STM32G474RE (Cortex-M4F, 170 MHz); on the compile and the link line.
set(KIWI_BOARD_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
# No QEMU machine emulates the G474: the image is cross-built, size- and heap-checked, and flashed.
set(KIWI_BOARD_OPENOCD_CONFIG -f interface/stlink.cfg -f target/stm32g4x.cfg)
# The application images' own code (controller, application templates):
# sqrtf as an inline vsqrt.f32 (no errno to set). GCC already fuses
# multiply-adds (vfma) in C++ by default; the host reference does not
# (-ffp-contract=off), which the float closed-loop comparison allows for.
set(KIWI_BOARD_APP_FLAGS -fno-math-errno)
