/* STM32G474RE: 512 KiB flash in two 256 KiB banks (the image stays in bank 1,
 * parameter pages at the end of bank 2); SRAM1 80 KiB + SRAM2 16 KiB from
 * 0x20000000, and CCM SRAM 32 KiB at 0x10000000 (on the core's instruction
 * and data buses, no wait state, no DMA; also aliased at 0x20018000, so RAM
 * stops short of it). The control tick runs from CCM SRAM (.ccmram below:
 * its code, copied there at reset) with the stack there too (the
 * application and controller objects live on main's stack: the tick's hot
 * data). */
MEMORY
{
  FLASH  (rx)  : ORIGIN = 0x08000000, LENGTH = 256K
  CCMRAM (rwx) : ORIGIN = 0x10000000, LENGTH = 32K
  RAM    (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
}

/* main's frame, with the application, is 7.0 KiB (-fstack-usage); a gain
 * set's commit, written in the main loop, adds 1.7 KiB (GainSets::write and
 * the controller it builds in place), and the tick interrupt preempting it
 * (tick, then CAN poll) under 1.2 KiB: 11 KiB leaves the rest of CCM to the
 * tick's code. */
__stack_size = 11K;
ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector.core))
    KEEP(*(.isr_vector.device))
  } > FLASH

  /* The control tick's code, by (mangled) function name: the drive tick,
   * the controller's observe and control halves, their saturation and its reset, the
   * safety checks, the state machine's fault entry points, and the board's
   * tick interrupt, the drive image's run_tick (its handler, which then runs
   * the CAN poll, stays in flash) and the peripherals the tick reads and writes.
   * firmware/images/tick_placement_check.py fails if anything the tick
   * calls stays in flash. */
  .ccmram : ALIGN(4)
  {
    __ccmram_start = .;
    *(.text.TIM1_UP_TIM16_IRQHandler)
    *(.text._ZN4kiwi5board7PwmTick12on_interruptEv)
    *(.text._ZN12_GLOBAL__N_18run_tick*)
    *(.text._ZN*4kiwi5board10DriveStage*)
    *(.text._ZN*4kiwi5board13EncoderTimers*)
    *(.text._ZN*4kiwi5board12CurrentSense*)
    *(.text._ZN*4kiwi5board19IndependentWatchdog4kickEv)
    *(.text._ZN*4kiwi5board10CycleClock*)
    *(.text._ZN*4kiwi8firmware16DriveApplication*7on_tickEv)
    *(.text._ZN*4kiwi8firmware9DriveTick*)
    *(.text._ZN*4kiwi8firmware13SafetyMonitor5check*)
    *(.text._ZN*4kiwi8firmware17DriveStateMachine*)
    *(.text._ZN*4kiwi8firmware13ExcitationRun*)
    *(.text._ZN*4kiwi8firmware15CaptureRecorder*)
    *(.text._ZN*4kiwi8firmware16excitation_value*)
    /* the excitation's sinf and cosf (newlib's float kernels; their tables stay in flash) */
    *libm.a:lib_a-sf_sin.o(.text .text.*)
    *libm.a:lib_a-sf_cos.o(.text .text.*)
    *libm.a:lib_a-kf_sin.o(.text .text.*)
    *libm.a:lib_a-kf_cos.o(.text .text.*)
    *libm.a:lib_a-ef_rem_pio2.o(.text .text.*)
    *libm.a:lib_a-kf_rem_pio2.o(.text .text.*)
    *libm.a:lib_a-sf_floor.o(.text .text.*)
    *libm.a:lib_a-sf_scalbn.o(.text .text.*)
    *libm.a:lib_a-sf_fabs.o(.text .text.*)
    *(.text._ZN*4kiwi7control15DriveControllerIfE7observe*)
    *(.text._ZN*4kiwi7control15DriveControllerIfE17observe_symmetric*)
    *(.text._ZN*4kiwi7control15DriveControllerIfE7control*)
    /* reset: an excursion's brake starts the controller afresh in its tick */
    *(.text._ZN*4kiwi7control15DriveControllerIfE5reset*)
    *(.text._ZN*4kiwi7control*limit_keeping_torque_direction*)
    *(.text._ZN*4kiwi7control*saturate_keeping_direction*)
    /* the 3x3 float matrix times 3-vector product, which GCC keeps out of line */
    *(.text._ZN5Eigen8internal26call_dense_assignment_loopINS_6MatrixIfLi3ELi1ELi0ELi3ELi1EEENS_7ProductINS2_IfLi3ELi3ELi0ELi3ELi3EEES3_Li1EEENS0_9assign_opIffEEEEvRT_RKT0_RKT1_*)
    . = ALIGN(4);
    __ccmram_end = .;
  } > CCMRAM AT > FLASH
  __ccmram_load_start = LOADADDR(.ccmram);

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : ALIGN(4)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load_start = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . = . + __stack_size;
    __stack_top = .;
  } > CCMRAM

  /DISCARD/ : { *(.fini_array*) *(.comment) }
}
