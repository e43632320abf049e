/* Minimal Cortex-M4F start for QEMU's mps2-an386: the vector table, FPU enable, then newlib's
 * rdimon crt0 (_start), which zeroes .bss, sets up semihosting stdio and calls main. */
#include <stdint.h>

extern uint32_t __stack_top, __etext, __data_start__, __data_end__;
extern void _start(void);

static void reset_handler(void) {
    /* CPACR: full access to CP10/CP11 (the FPU); the library is built for the hard-float ABI. */
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= (0xFu << 20);
    __asm volatile("dsb\n isb");
    /* QEMU loads .data at its load address in flash; newlib's crt0 zeroes .bss but does not copy
     * .data (a debugger would have loaded it), so copy it here. */
    const uint32_t *src = &__etext;
    for (uint32_t *dst = &__data_start__; dst < &__data_end__;) {
        *dst++ = *src++;
    }
    _start();
    for (;;) {
    }
}

static void fault_handler(void) {
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    &__stack_top, (void *)reset_handler, (void *)fault_handler, (void *)fault_handler,
    (void *)fault_handler, (void *)fault_handler, (void *)fault_handler, 0, 0, 0, 0,
    (void *)fault_handler, (void *)fault_handler, 0, (void *)fault_handler, (void *)fault_handler,
};
