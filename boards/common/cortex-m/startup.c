/* Reset handler shared by the Cortex-M boards: copy .data (and the code a
 * board runs from RAM, .ccmram: none unless its linker script has one), zero
 * .bss, enable the FPU (when built for one), run static constructors, call
 * main(). In C because ISO C++ forbids calling main(). */
#include <stdint.h>

/* Linker-script symbols (boards/<name>/linker.ld). */
extern uint32_t __data_load_start;
extern uint32_t __data_start;
extern uint32_t __data_end;
extern uint32_t __bss_start;
extern uint32_t __bss_end;
/* Weak: a board without a .ccmram section leaves them 0 (nothing to copy). */
extern uint32_t __ccmram_load_start __attribute__((weak));
extern uint32_t __ccmram_start __attribute__((weak));
extern uint32_t __ccmram_end __attribute__((weak));
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);
void kiwi_board_exit(int status);

__attribute__((noreturn)) void Reset_Handler(void) {
  const uint32_t* source = &__data_load_start;
  for (uint32_t* destination = &__data_start; destination < &__data_end;) {
    *destination++ = *source++;
  }
  const uint32_t* code = &__ccmram_load_start;
  for (uint32_t* destination = &__ccmram_start; destination < &__ccmram_end;) {
    *destination++ = *code++;
  }
  for (uint32_t* destination = &__bss_start; destination < &__bss_end;) {
    *destination++ = 0;
  }
#if defined(__ARM_FP)
  /* CPACR: full access to coprocessors CP10 and CP11 (the FPU). */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88U;
  *cpacr = *cpacr | (0xFU << 20U);
  __asm volatile("dsb\n isb" ::: "memory");
#endif
  for (void (**constructor)(void) = __init_array_start; constructor < __init_array_end; ++constructor) {
    (*constructor)();
  }
  kiwi_board_exit(main());
  for (;;) {
  }
}

/* Referenced by the vtables of abstract classes; never called. */
void __cxa_pure_virtual(void) {
  for (;;) {
  }
}
