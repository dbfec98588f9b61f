/* SPDX-License-Identifier: MIT */
/*
 * hal_encoder.h on TIM2 (32-bit counter on the STM32G474) in encoder mode 3 (RM0440 29.3.22:
 * SMS = 0011, both inputs counted on both edges: x4). ARR = 0xFFFFFFFF so the count wraps as an
 * int32_t does; no software extension is needed. Input filter f_DTS/8, N = 6 (IC1F = IC2F =
 * 1000): pulses shorter than ~0.3 us at 170 MHz are ignored. TIMx_SR.TERRF (encoder transition
 * error: both inputs changed at once, a lost or noisy signal) is reported once as
 * HAL_ENCODER_ERROR and cleared; the drive latches the fault.
 */
#include "hal/hal_encoder.h"

#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

#define ENC_FILTER UINT32_C(0x8)
#define ENC_AF 1u

void board_encoder_init(void)
{
    G4_REG(RCC_BASE + RCC_APB1ENR1_OFS) |= RCC_APB1ENR1_TIM2EN;
    (void)G4_REG(RCC_BASE + RCC_APB1ENR1_OFS);
    board_gpio_config(GPIOA_BASE, G4_PIN_ENC_A, 2u, ENC_AF);
    board_gpio_config(GPIOA_BASE, G4_PIN_ENC_B, 2u, ENC_AF);
    G4_REG(TIM2_BASE + TIM_CR1_OFS) = 0u;
    G4_REG(TIM2_BASE + TIM_CCMR1_OFS) = TIM_CCMR1_CC1S_TI1 | TIM_CCMR1_CC2S_TI2 |
                                        (ENC_FILTER << TIM_CCMR1_IC1F_SHIFT) |
                                        (ENC_FILTER << TIM_CCMR1_IC2F_SHIFT);
    G4_REG(TIM2_BASE + TIM_CCER_OFS) = 0u; /* non-inverted, rising polarity on both */
    G4_REG(TIM2_BASE + TIM_SMCR_OFS) = TIM_SMCR_SMS_ENC3;
    G4_REG(TIM2_BASE + TIM_PSC_OFS) = 0u;
    G4_REG(TIM2_BASE + TIM_ARR_OFS) = UINT32_C(0xFFFFFFFF);
    G4_REG(TIM2_BASE + TIM_CNT_OFS) = 0u;
    G4_REG(TIM2_BASE + TIM_SR_OFS) = 0u;
    G4_REG(TIM2_BASE + TIM_CR1_OFS) = TIM_CR1_CEN;
}

hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    *counts = (int32_t)G4_REG(TIM2_BASE + TIM_CNT_OFS);
    if ((G4_REG(TIM2_BASE + TIM_SR_OFS) & TIM_SR_TERRF) != 0u) {
        G4_REG(TIM2_BASE + TIM_SR_OFS) = ~TIM_SR_TERRF; /* rc_w0 */
        return HAL_ENCODER_ERROR;
    }
    return HAL_ENCODER_OK;
}
