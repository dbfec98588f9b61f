/* SPDX-License-Identifier: MIT */
/*
 * hal_drive.h: the analog command on DAC1 channel 1 (PA4, RM0440 22), 12 bits over 0..VREF+
 * (3.3 V = VDDA on the Nucleo), output buffer on, mid-scale = 0 V. An external difference
 * amplifier makes the +-10 V command: Vout = (Vdac - 1.65 V) x 6.06 (README, "STM32G474
 * Nucleo"). Enable on PB10 (high = enabled), fault on PB4 (low = fault, pull-up on).
 */
#include "hal/hal_drive.h"

#include "board_common/dac_code.h"
#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

void board_drive_init(void)
{
    G4_REG(RCC_BASE + RCC_AHB2ENR_OFS) |= RCC_AHB2ENR_DAC1EN;
    (void)G4_REG(RCC_BASE + RCC_AHB2ENR_OFS);
    board_gpio_config(GPIOA_BASE, G4_PIN_DAC, 3u, 0u); /* analog */
    G4_REG(DAC1_BASE + DAC_CR_OFS) = 0u;
    /* RM0440 22.7.16: MODE1 written while EN1 = 0; HFSEL for HCLK above 160 MHz */
    G4_REG(DAC1_BASE + DAC_MCR_OFS) = DAC_MCR_MODE1_NORMAL_BUF | DAC_MCR_HFSEL_160MHZ;
    G4_REG(DAC1_BASE + DAC_DHR12R1_OFS) = dac_code_from_v(0.0f);
    G4_REG(DAC1_BASE + DAC_CR_OFS) = DAC_CR_EN1; /* TEN1 = 0: DHR -> DOR on the next APB clock */
}

void hal_drive_set_command(float cmd_v)
{
    G4_REG(DAC1_BASE + DAC_DHR12R1_OFS) = dac_code_from_v(cmd_v);
}

void hal_drive_enable(bool on)
{
    board_gpio_write(GPIOB_BASE, G4_PIN_ENABLE, on);
}

bool hal_drive_fault(void)
{
    return !board_gpio_read(GPIOB_BASE, G4_PIN_FAULT);
}
