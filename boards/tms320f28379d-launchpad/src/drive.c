/* SPDX-License-Identifier: MIT */
/*
 * hal_drive.h: the analog command on buffered DAC A (DACOUTA, pin ADCINA0), 12 bits over
 * 0..VREFHI (3.0 V on the LaunchPad), mid-scale = 0 V. An external difference amplifier makes
 * the +-10 V command: Vout = (Vdac - 1.5 V) x 6.667 (README, "TMS320F28379D LaunchPad").
 * Enable on GPIO14 (high = enabled), fault on GPIO15 (low = fault).
 */
#include "hal/hal_drive.h"

#include "board_common/dac_code.h"
#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

void board_drive_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR16_OFS) |= UINT32_C(0x00010000); /* DAC_A */
    F28_REG16(DACA_BASE + DAC_DACCTL_OFS) = DAC_DACCTL_DACREFSEL;  /* VREFHI, load on SYSCLK */
    F28_REG16(DACA_BASE + DAC_DACVALS_OFS) = dac_code_from_v(0.0f);
    F28_REG16(DACA_BASE + DAC_DACOUTEN_OFS) = 0x0001u;
    F28_EDIS;
}

void hal_drive_set_command(float cmd_v)
{
    F28_REG16(DACA_BASE + DAC_DACVALS_OFS) = dac_code_from_v(cmd_v);
}

void hal_drive_enable(bool on)
{
    board_gpio_write_a(F28_PIN_ENABLE, on);
}

bool hal_drive_fault(void)
{
    return !board_gpio_read_a(F28_PIN_FAULT);
}
