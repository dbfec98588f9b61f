/* SPDX-License-Identifier: MIT */
/*
 * hal_timer.h for the board template: the control interrupt. boards/common's timer_period
 * picks prescaler and period for the rate; the port writes them and wires the interrupt.
 */
#include "hal/hal_timer.h"

#include "board_common/timer_period.h"
#include "board_template/board.h"
#include "servo/app/servo.h"

/* PORT: the timer's clock and the widths of its prescaler and reload registers. */
static const timer_period_limits_t k_timer = {(uint32_t)TEMPLATE_SYSCLK_HZ, UINT32_C(65536), UINT32_C(0xFFFF)};

/* Interrupt context. PORT: clear the timer's flag first, run servo_isr, then an overrun is
 * the flag set again before returning (the next period began while this one ran). */
void board_timer_isr(void)
{
    g_template_regs.timer_pending = false;
    servo_isr();
    if (g_template_regs.timer_pending) {
        g_template_regs.timer_overrun = true;
    }
}

/* Boot context. PORT: clock the timer, stop it, set the interrupt's priority. */
void board_timer_init(void)
{
    g_template_regs.timer_running = false;
    g_template_regs.timer_pending = false;
    g_template_regs.timer_overrun = false;
}

/* hal_timer_nominal_rate_hz: any context. The rate the clock tree was designed for. */
int32_t hal_timer_nominal_rate_hz(void)
{
    return TEMPLATE_NOMINAL_RATE_HZ;
}

/* hal_timer_start: background context. Run servo_isr at rate_hz (1..40000 Hz, clamped) from
 * the next period on. PORT: stop, write prescale - 1 and period - 1, clear a stale flag, then
 * enable the interrupt and the counter. */
void hal_timer_start(int32_t rate_hz)
{
    const timer_period_t t = timer_period_choose(&k_timer, rate_hz);
    hal_timer_stop();
    g_template_regs.timer_prescale = t.prescale;
    g_template_regs.timer_period = t.period_counts;
    g_template_regs.timer_pending = false;
    g_template_regs.timer_running = true;
}

/* hal_timer_stop: background context. On return servo_isr neither runs nor will run; a
 * pending request is discarded. PORT: disable the interrupt at the controller (NVIC_ICER + DSB
 * + ISB, PIEIER with interrupts off), stop the counter, clear the pending flags. */
void hal_timer_stop(void)
{
    g_template_regs.timer_running = false;
    g_template_regs.timer_pending = false;
}

/* hal_timer_take_overrun: interrupt context. True once per overrun; reading clears it. */
bool hal_timer_take_overrun(void)
{
    if (!g_template_regs.timer_overrun) {
        return false; /* the usual tick: a load and a branch, no store */
    }
    g_template_regs.timer_overrun = false;
    return true;
}
