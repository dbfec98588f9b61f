/* SPDX-License-Identifier: MIT */
/*
 * hal_drive.h: the analog command on DAC1 channel 1 (PA4, RM0440 22), 12 bits over 0..VREF+
 * (3.3 V = VDDA on the Nucleo), output buffer on, mid-scale = 0 V. An external difference
 * amplifier makes the +-10 V command: Vout = (Vdac - 1.65 V) x 6.06 (README, "STM32G474
 * Nucleo"). Enable on PB10 (high = enabled), fault on PB4 (low = fault, pull-up on).
 */
#include "hal/hal_drive.h"

#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

#define DRIVE_RANGE_V 10.0f
#define DRIVE_MID_CODE 2048.0f
#define DRIVE_CODES_PER_V 204.7f /* 2047 codes for 10 V */
#define DRIVE_CODE_MAX 4095u

static uint32_t drive_code(float cmd_v)
{
    float v = cmd_v;
    if (!(v == v)) {
        v = 0.0f; /* NaN: zero command */
    }
    if (v > DRIVE_RANGE_V) {
        v = DRIVE_RANGE_V;
    }
    if (v < -DRIVE_RANGE_V) {
        v = -DRIVE_RANGE_V;
    }
    const float code = DRIVE_MID_CODE + v * DRIVE_CODES_PER_V + 0.5f;
    const uint32_t c = (uint32_t)code;
    return (c > DRIVE_CODE_MAX) ? DRIVE_CODE_MAX : c;
}

void board_drive_init(void)
{
    G4_REG(RCC_BASE + RCC_AHB2ENR_OFS) |= RCC_AHB2ENR_DAC1EN;
    (void)G4_REG(RCC_BASE + RCC_AHB2ENR_OFS);
    board_gpio_config(GPIOA_BASE, G4_PIN_DAC, 3u, 0u); /* analog */
    G4_REG(DAC1_BASE + DAC_CR_OFS) = 0u;
    /* RM0440 22.7.16: MODE1 written while EN1 = 0; HFSEL for HCLK above 160 MHz */
    G4_REG(DAC1_BASE + DAC_MCR_OFS) = DAC_MCR_MODE1_NORMAL_BUF | DAC_MCR_HFSEL_160MHZ;
    G4_REG(DAC1_BASE + DAC_DHR12R1_OFS) = drive_code(0.0f);
    G4_REG(DAC1_BASE + DAC_CR_OFS) = DAC_CR_EN1; /* TEN1 = 0: DHR -> DOR on the next APB clock */
}

void hal_drive_set_command(float cmd_v)
{
    G4_REG(DAC1_BASE + DAC_DHR12R1_OFS) = drive_code(cmd_v);
}

void hal_drive_enable(bool on)
{
    board_gpio_write(GPIOB_BASE, G4_PIN_ENABLE, on);
}

bool hal_drive_fault(void)
{
    return !board_gpio_read(GPIOB_BASE, G4_PIN_FAULT);
}
