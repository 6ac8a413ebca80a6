# Cortex-M3 without FPU (ARM MPS2 FPGA image AN385, qemu-system-arm -M mps2-an385).
# Soft-float ABI: a floating-point instruction anywhere would fault here.
set(KIWI_BOARD_CPU_FLAGS -mcpu=cortex-m3 -mthumb -mfloat-abi=soft)
set(KIWI_BOARD_QEMU_MACHINE mps2-an385)
