/* SPDX-License-Identifier: Apache-2.0 */
/*
 * startup.c — reset handler and vector table of the STM32F405 image
 * (RM0090 table 61: 16 core exceptions + 82 interrupts).
 * Reset: thread on its own stack (PSP; handlers on MSP, see Reset_Handler),
 * VTOR set to this table, FPU on (CPACR CP10/CP11 full access) before any float instruction,
 * .data copied from flash, .bss zeroed, main(). Every fault and unexpected
 * interrupt turns the motors off in hardware first; the emulation build then
 * reports on semihosting stderr and exits with status 3, the board spins
 * until the watchdog resets it (pins back to reset state = motors off).
 */
#include <stdint.h>
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack, _ehstack;
int main(void);
void Reset_Handler(void);
static void reset_c(void);
void Default_Handler(void);
void HardFault_Handler(void);

typedef void (*vector_t)(void);
#define NUM_IRQ 82
static const vector_t s_vectors[16 + NUM_IRQ];

/* Two stacks (stm32f405.ld): the reset sets MSP to the handler stack (the
 * table's first word); here the thread switches to the process stack
 * (PSP = top of the 4 KB thread stack, CONTROL.SPSEL = 1) before any C
 * code runs. A thread-stack overflow then faults into a handler that runs
 * on the handler stack and turns the motors off, instead of locking the
 * core up (a fault while stacking onto an exhausted MSP) with the last
 * duty on the wheels until the watchdog fires. */
__attribute__((naked)) void Reset_Handler(void)
{
    __asm volatile("ldr r0, =_estack\n\t"
                   "msr psp, r0\n\t"
                   "movs r0, #2\n\t"
                   "msr control, r0\n\t"
                   "isb\n\t"
                   "b %0\n\t"
                   ".ltorg" ::"i"(reset_c)
                   : "r0");
}

static __attribute__((used)) void reset_c(void)
{
    /* Our table, wherever we were started from: after dfu-util's :leave
     * (BOOT0 still high) address 0 is the ST boot loader's table, and a
     * fault or the break interrupt would run its handlers, not ours. */
    STM32_SCB_VTOR = (uint32_t)(uintptr_t)s_vectors;
    STM32_SCB_CPACR |= (0xFu << 20);
    __asm volatile("dsb\n\tisb" ::: "memory");
    const uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
    (void)main();
    stm32_motor_kill();
    for (;;) {
    }
}

static void fault(const char *what)
{
    stm32_motor_kill();
#if UPRIGHT_EMU
    int on = 1;
    float duty[2] = {1.0f, 1.0f};
    stm32_emu_motor_state(duty, &on, 0);
    stm32_sh_puts("upright-emu: ");
    stm32_sh_puts(what);
    if (on || duty[0] != 0.0f || duty[1] != 0.0f) {
        stm32_sh_puts(": MOTORS STILL ENABLED\n");
        stm32_sh_exit(5u);
    }
    stm32_sh_puts(": motors off\n");
    stm32_sh_exit(3u);
#else
    (void)what;
    for (;;) {
        /* motors are off; the IWDG (if started) resets the MCU */
    }
#endif
}

void Default_Handler(void)
{
    fault("unexpected interrupt");
}

void HardFault_Handler(void)
{
    fault("hard fault");
}

static void nmi_handler(void)
{
    fault("NMI (clock security: HSE failed)");
}

static void memmanage_handler(void)
{
    fault("memory management fault");
}

static void busfault_handler(void)
{
    fault("bus fault");
}

static void usagefault_handler(void)
{
    fault("usage fault");
}

#define D  Default_Handler
#define D8 D, D, D, D, D, D, D, D
__attribute__((section(".isr_vector"), used)) static const vector_t s_vectors[16 + NUM_IRQ] = {
    (vector_t)(uintptr_t)&_ehstack, /* MSP: the handler stack */
    Reset_Handler,
    nmi_handler,
    HardFault_Handler,
    memmanage_handler,
    busfault_handler,
    usagefault_handler,
    D,
    D,
    D,
    D,
    D, /* SVCall */
    D, /* debug monitor */
    D,
    D, /* PendSV */
    SysTick_Handler,
    /* IRQ 0..22 */
    D8,
    D8,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    /* IRQ 23: EXTI lines 5-9 (right wheel hall sensors) */
    EXTI9_5_IRQHandler,
    /* IRQ 24: TIM1 break / TIM9 */
    TIM1_BRK_TIM9_IRQHandler,
    /* IRQ 25..39 */
    D8,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    /* IRQ 40: EXTI lines 10-15 (left wheel hall sensors) */
    EXTI15_10_IRQHandler,
    /* IRQ 41..81 */
    D8,
    D8,
    D8,
    D8,
    D8,
    D,
};
_Static_assert(STM32_IRQ_TIM1_BRK_TIM9 == 24u && STM32_IRQ_EXTI9_5 == 23u && STM32_IRQ_EXTI15_10 == 40u,
               "vector table layout");
