/* SPDX-License-Identifier: MIT */
/*
 * hal_timer.h on CPU Timer 0 -> PIE group 1, INTx7 (TINT0) -> CPU INT1 -> the control
 * interrupt, which calls servo_isr. Overrun: TCR.TIF set again before the ISR returns.
 */
#include "hal/hal_timer.h"

#include "board_common/timer_period.h"
#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"
#include "servo/app/servo.h"

#define TIMER_TCR (CPUTIMER0_BASE + CPUTIMER_TCR_OFS)

static volatile uint32_t g_ticks;
static volatile bool g_running;
static bool g_overrun; /* interrupt context only */

/* The control interrupt, run from RAM (.TI.ramfunc). */
F28_RAMFUNC F28_INTERRUPT void board_timer0_isr(void)
{
    /* clear TIF (write 1) without reloading (TRB = 0) or stopping (TSS = 0) */
    F28_REG16(TIMER_TCR) = (uint16_t)((F28_REG16(TIMER_TCR) & (CPUTIMER_TCR_TIE | CPUTIMER_TCR_FREE)) |
                                      CPUTIMER_TCR_TIF);
    g_ticks = g_ticks + 1u;
    servo_isr();
    if ((F28_REG16(TIMER_TCR) & CPUTIMER_TCR_TIF) != 0u) {
        g_overrun = true; /* the next period started before this one's work was done */
    }
    F28_REG16(PIECTRL_BASE + PIE_PIEACK_OFS) = PIE_GROUP1;
}

void board_timer_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR0_OFS) |= UINT32_C(0x00000008); /* CPUTIMER0 */
    F28_REG32(PIEVECTTABLE_BASE + PIEVECT_TIMER0_OFS) = (uint32_t)(uintptr_t)&board_timer0_isr;
    F28_EDIS;
    F28_REG16(TIMER_TCR) = CPUTIMER_TCR_TSS;
    F28_REG16(CPUTIMER0_BASE + CPUTIMER_TPR_OFS) = 0x0000u;
    F28_REG16(CPUTIMER0_BASE + CPUTIMER_TPRH_OFS) = 0x0000u;
    g_running = false;
}

uint32_t board_timer_ticks(void)
{
    return g_ticks;
}

bool board_timer_running(void)
{
    return g_running;
}

int32_t hal_timer_nominal_rate_hz(void)
{
    return F28_NOMINAL_RATE_HZ;
}

void hal_timer_start(int32_t rate_hz)
{
    /* PRD + 1 SYSCLK cycles per period: a 32-bit counter, the prescaler (TPR) left at /1 */
    static const timer_period_limits_t k_timer0 = {(uint32_t)F28_SYSCLK_HZ, UINT32_C(1), UINT32_C(0xFFFFFFFF)};
    const timer_period_t t = timer_period_choose(&k_timer0, rate_hz);
    hal_timer_stop();
    F28_REG32(CPUTIMER0_BASE + CPUTIMER_PRD_OFS) = t.period_counts - 1u;
    F28_REG16(TIMER_TCR) = (uint16_t)(CPUTIMER_TCR_TSS | CPUTIMER_TCR_TRB | CPUTIMER_TCR_TIF);
    const uint16_t st1 = F28_DINT_SAVE();
    F28_REG16(PIECTRL_BASE + PIE_PIEIER1_OFS) |= PIE_INTX7;
    F28_IER |= PIE_GROUP1;
    g_running = true;
    F28_REG16(TIMER_TCR) = (uint16_t)(CPUTIMER_TCR_TIE | CPUTIMER_TCR_FREE); /* TSS = 0: run */
    F28_INT_RESTORE(st1);
}

void hal_timer_stop(void)
{
    /* SPRUHM8 PIE: clear a PIEIER bit with interrupts disabled, then discard the pending
     * request in PIEIFR and the CPU's IFR before interrupts come back. */
    const uint16_t st1 = F28_DINT_SAVE();
    F28_REG16(TIMER_TCR) = (uint16_t)(CPUTIMER_TCR_TSS | CPUTIMER_TCR_TIF);
    F28_REG16(PIECTRL_BASE + PIE_PIEIER1_OFS) &= (uint16_t)~PIE_INTX7;
    for (int16_t i = 0; i < 5; ++i) {
        F28_BARRIER();
    }
    F28_REG16(PIECTRL_BASE + PIE_PIEIFR1_OFS) &= (uint16_t)~PIE_INTX7;
    F28_IFR &= (uint16_t)~PIE_GROUP1;
    F28_REG16(PIECTRL_BASE + PIE_PIEACK_OFS) = PIE_GROUP1;
    g_running = false;
    F28_INT_RESTORE(st1);
}

bool hal_timer_take_overrun(void)
{
    if (!g_overrun) {
        return false; /* the usual tick: a load and a branch, no store */
    }
    g_overrun = false;
    return true;
}
