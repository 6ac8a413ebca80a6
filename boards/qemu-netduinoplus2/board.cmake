# CPU and FPU of the STM32F405 (Cortex-M4F); on the compile and the link line.
set(KIWI_BOARD_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
set(KIWI_BOARD_QEMU_MACHINE netduinoplus2)
set(KIWI_BOARD_CLOSED_LOOP float)  # the closed-loop image runs the float controller
# The application images' own code (controller, application templates): fused
# multiply-adds (vfma; ISO C++ mode turns contraction off) and an inline vsqrt
# (no errno): mean float tick 1955 -> 1711 instructions. Float results then
# differ from the host's in the last bits; the closed-loop comparison allows that.
set(KIWI_BOARD_APP_FLAGS -ffp-contract=fast -fno-math-errno)
