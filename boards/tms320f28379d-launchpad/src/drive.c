/* SPDX-License-Identifier: MIT */
/*
 * hal_drive.h: the analog command on buffered DAC A (DACOUTA, pin ADCINA0), 12 bits over
 * 0..VREFHI (3.0 V on the LaunchPad), mid-scale = 0 V. An external difference amplifier makes
 * the +-10 V command: Vout = (Vdac - 1.5 V) x 6.667 (README, "TMS320F28379D LaunchPad").
 * Enable on GPIO14 (high = enabled), fault on GPIO15 (low = fault).
 */
#include "hal/hal_drive.h"

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

#define DRIVE_RANGE_V 10.0f
#define DRIVE_MID_CODE 2048.0f
#define DRIVE_CODES_PER_V 204.7f /* 2047 codes for 10 V */
#define DRIVE_CODE_MAX 4095u

static uint16_t drive_code(float cmd_v)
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
    const uint16_t c = (uint16_t)code;
    return (c > DRIVE_CODE_MAX) ? (uint16_t)DRIVE_CODE_MAX : c;
}

void board_drive_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR16_OFS) |= UINT32_C(0x00010000); /* DAC_A */
    F28_REG16(DACA_BASE + DAC_DACCTL_OFS) = DAC_DACCTL_DACREFSEL;  /* VREFHI, load on SYSCLK */
    F28_REG16(DACA_BASE + DAC_DACVALS_OFS) = drive_code(0.0f);
    F28_REG16(DACA_BASE + DAC_DACOUTEN_OFS) = 0x0001u;
    F28_EDIS;
}

void hal_drive_set_command(float cmd_v)
{
    F28_REG16(DACA_BASE + DAC_DACVALS_OFS) = drive_code(cmd_v);
}

void hal_drive_enable(bool on)
{
    board_gpio_write_a(F28_PIN_ENABLE, on);
}

bool hal_drive_fault(void)
{
    return !board_gpio_read_a(F28_PIN_FAULT);
}
