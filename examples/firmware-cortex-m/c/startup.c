/* Minimal Cortex-M start-up: vector table, FPU on (on a core that has one), .data copied,
   .bss zeroed, newlib's semihosting I/O (rdimon) opened, then main; its return value is the
   exit status. The same file serves the Cortex-M4F (hard float) and the Cortex-M0 (soft
   float) builds. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __stack_top, __etext, __data_start__, __data_end__, __bss_start__, __bss_end__;
extern void initialise_monitor_handles(void);
extern int main(void);

void reset_handler(void) {
#if defined(__ARM_FP)
    /* Full access to CP10/CP11 (the FPU, CPACR bits 20-23) before any floating-point
       instruction: the FPU is off at reset, and the first one would fault (UsageFault,
       NOCP), which ends in fault_handler's loop. A core without an FPU (Cortex-M0, soft
       float: __ARM_FP undefined) has no CPACR to write. */
    *(volatile uint32_t *)0xE000ED88 |= (0xFu << 20);
    __asm volatile("dsb\n isb");
#endif
    uint32_t *src = &__etext, *dst = &__data_start__;
    while (dst < &__data_end__) *dst++ = *src++;
    for (dst = &__bss_start__; dst < &__bss_end__;) *dst++ = 0;
    initialise_monitor_handles();
    exit(main());
}

static void fault_handler(void) {
    for (;;) {}
}

__attribute__((section(".vectors"), used)) const void *const vectors[16] = {
    &__stack_top, (void *)reset_handler, (void *)fault_handler, (void *)fault_handler,
    (void *)fault_handler, (void *)fault_handler, (void *)fault_handler, 0, 0, 0, 0,
    (void *)fault_handler, (void *)fault_handler, 0, (void *)fault_handler, (void *)fault_handler,
};
