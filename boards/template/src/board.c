/* SPDX-License-Identifier: MIT */
/*
 * hal_board.h for the board template. How to port: copy boards/template/ to boards/<board>/,
 * then for each HAL function below replace the stand-in (g_template_regs) by the register code
 * its comment asks for; keep the boards/common calls. docs/porting.md lists what each function
 * must do and in which context; tests/cross builds this folder on the host (cross.template_*).
 */
#include "hal/hal_board.h"

#include "board_template/board.h"

template_regs_t g_template_regs;

/* hal_board_init: boot context, called once by servo_init before anything else.
 * PORT: clocks (PLL, flash wait states) first, then the microsecond clock, pins, and each
 * peripheral; the control timer configured but stopped (servo_init starts it last); enable
 * interrupts at the end. */
void hal_board_init(void)
{
    g_template_regs.time_us = 0u;
    board_encoder_init();
    board_drive_init();
    board_can_init();
    board_nvm_init();
    board_timer_init();
    g_template_regs.irq_mask = 0u; /* PORT: enable interrupts ("cpsie i", EINT) */
}

/* hal_board_critical_enter: background context. Block the control interrupt, return the
 * previous mask. PORT: "mrs primask; cpsid i" (Cortex-M), DINT returning ST1 (C28x). */
uint32_t hal_board_critical_enter(void)
{
    const uint32_t saved = g_template_regs.irq_mask;
    g_template_regs.irq_mask = 1u;
    return saved;
}

/* hal_board_critical_exit: background context. Restore the mask critical_enter returned.
 * PORT: "msr primask" (Cortex-M), restore ST1.INTM (C28x). */
void hal_board_critical_exit(uint32_t saved)
{
    g_template_regs.irq_mask = saved & 1u;
}

/* hal_board_barrier: any context. Every store before it visible before any after it.
 * PORT: "dmb" (Cortex-M), a compiler barrier (C28x). */
void hal_board_barrier(void)
{
    __asm__ volatile("" ::: "memory"); /* PORT: the target's barrier; a compiler barrier here */
}

/* hal_board_time_us: any context. Microseconds from boot, counting up, wrapping.
 * PORT: a free-running 32-bit timer at 1 MHz (TIM5 on the G474, CPU Timer 1 on the F28379D). */
uint32_t hal_board_time_us(void)
{
    return g_template_regs.time_us;
}
