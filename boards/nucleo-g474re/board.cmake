# CPU and FPU of the STM32G474RE (Cortex-M4F, 170 MHz); on the compile and the link line.
set(KIWI_BOARD_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
# No QEMU machine emulates the G474: the image is cross-built, size- and heap-checked, and flashed.
set(KIWI_BOARD_OPENOCD_CONFIG -f interface/stlink.cfg -f target/stm32g4x.cfg)
set(KIWI_BOARD_IMAGE_MAIN main_nucleo_g474re.cpp)
# The application images' own code (controller, application templates): fused
# multiply-adds (vfma; ISO C++ mode turns contraction off) and an inline vsqrt
# (no errno): mean float tick 1955 -> 1711 instructions. Float results then
# differ from the host's in the last bits; the closed-loop comparison allows that.
set(KIWI_BOARD_APP_FLAGS -ffp-contract=fast -fno-math-errno)
