/* SPDX-License-Identifier: MIT */
/*
 * hal_timer.h on the basic timer TIM6 (RM0440 31): update event at the control rate -> NVIC
 * TIM6_DAC (IRQ 54) -> TIM6_DAC_IRQHandler -> servo_isr. Overrun: SR.UIF set again before the
 * handler returns (the next period began while this one's work was running).
 * TIM6 counts the APB1 timer clock, 170 MHz (PPRE1 = /1); PSC and ARR are 16 bits each.
 */
#include "hal/hal_timer.h"

#include "board_common/timer_period.h"
#include "board_g474/board.h"
#include "board_g474/g474_regs.h"
#include "servo/app/servo.h"

#define TIMER_IRQ_WORD (IRQ_TIM6_DAC / 32u)
#define TIMER_IRQ_BIT (UINT32_C(1) << (IRQ_TIM6_DAC % 32u))
#define TIMER_IRQ_PRIORITY UINT32_C(0x40) /* priority 4 of 0..15 (upper four bits) */

static volatile uint32_t g_ticks;
static volatile bool g_running;
static bool g_overrun; /* interrupt context only */

void TIM6_DAC_IRQHandler(void)
{
    G4_REG(TIM6_BASE + TIM_SR_OFS) = ~TIM_SR_UIF; /* rc_w0: write 0 clears UIF only */
    g_ticks = g_ticks + 1u;
    servo_isr();
    if ((G4_REG(TIM6_BASE + TIM_SR_OFS) & TIM_SR_UIF) != 0u) {
        g_overrun = true;
    }
    /* the UIF clear must reach TIM6 before exception return, or the IRQ re-enters at once */
    G4_ASM("dsb");
}

void board_timer_init(void)
{
    G4_REG(RCC_BASE + RCC_APB1ENR1_OFS) |= RCC_APB1ENR1_TIM6EN;
    (void)G4_REG(RCC_BASE + RCC_APB1ENR1_OFS);
    G4_REG(TIM6_BASE + TIM_CR1_OFS) = 0u;
    G4_REG(TIM6_BASE + TIM_DIER_OFS) = 0u;
    /* NVIC_IPRn: four byte-wide priority fields per word; read-modify-write the word */
    const uint32_t ipr = NVIC_IPR0 + 4u * (IRQ_TIM6_DAC / 4u);
    const uint32_t sh = 8u * (IRQ_TIM6_DAC % 4u);
    G4_REG(ipr) = (G4_REG(ipr) & ~(UINT32_C(0xFF) << sh)) | (TIMER_IRQ_PRIORITY << sh);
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
    return G4_NOMINAL_RATE_HZ;
}

void hal_timer_start(int32_t rate_hz)
{
    /* (PSC + 1)(ARR + 1) timer clocks per period, both in 16 bits (boards/common) */
    static const timer_period_limits_t k_tim6 = {(uint32_t)G4_SYSCLK_HZ, UINT32_C(65536), UINT32_C(0xFFFF)};
    const timer_period_t t = timer_period_choose(&k_tim6, rate_hz);
    hal_timer_stop();
    G4_REG(TIM6_BASE + TIM_PSC_OFS) = t.prescale - 1u;
    G4_REG(TIM6_BASE + TIM_ARR_OFS) = t.period_counts - 1u;
    G4_REG(TIM6_BASE + TIM_CR1_OFS) = TIM_CR1_URS | TIM_CR1_ARPE;
    G4_REG(TIM6_BASE + TIM_EGR_OFS) = TIM_EGR_UG; /* load PSC and ARR; URS: no UIF from UG */
    G4_REG(TIM6_BASE + TIM_SR_OFS) = 0u;
    G4_REG(TIM6_BASE + TIM_DIER_OFS) = TIM_DIER_UIE;
    G4_REG(NVIC_ICPR0 + 4u * TIMER_IRQ_WORD) = TIMER_IRQ_BIT;
    g_running = true;
    G4_REG(NVIC_ISER0 + 4u * TIMER_IRQ_WORD) = TIMER_IRQ_BIT;
    G4_REG(TIM6_BASE + TIM_CR1_OFS) = TIM_CR1_URS | TIM_CR1_ARPE | TIM_CR1_CEN;
}

void hal_timer_stop(void)
{
    /* NVIC disable first, then stop the counter and discard a pending request: after the DSB/ISB
     * no TIM6 interrupt can be taken (ARMv7-M ARM B3.4: effect of NVIC_ICER after DSB + ISB). */
    G4_REG(NVIC_ICER0 + 4u * TIMER_IRQ_WORD) = TIMER_IRQ_BIT;
    G4_ASM("dsb\n\tisb");
    G4_REG(TIM6_BASE + TIM_CR1_OFS) = 0u;
    G4_REG(TIM6_BASE + TIM_DIER_OFS) = 0u;
    G4_REG(TIM6_BASE + TIM_SR_OFS) = 0u;
    G4_REG(NVIC_ICPR0 + 4u * TIMER_IRQ_WORD) = TIMER_IRQ_BIT;
    g_running = false;
}

bool hal_timer_take_overrun(void)
{
    if (!g_overrun) {
        return false; /* the usual tick: a load and a branch, no store */
    }
    g_overrun = false;
    return true;
}
