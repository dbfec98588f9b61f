/* SPDX-License-Identifier: MIT */
/*
 * hal_drive.h for the board template: the +-10 V command through a 12-bit DAC (boards/common's
 * dac_code_from_v: NaN -> 0 V, saturated, rounded), the amplifier's enable and fault.
 */
#include "hal/hal_drive.h"

#include "board_common/dac_code.h"
#include "board_template/board.h"

/* Boot context. PORT: clock the DAC, its pin analog, 0 V written before the output is on;
 * the enable pin low (disabled) before it drives; the fault input with its pull-up. */
void board_drive_init(void)
{
    g_template_regs.dac_code = dac_code_from_v(0.0f);
    g_template_regs.drive_enable_pin = false;
}

/* hal_drive_set_command: interrupt context. PORT: write the code to the DAC's data register. */
void hal_drive_set_command(float cmd_v)
{
    g_template_regs.dac_code = dac_code_from_v(cmd_v);
}

/* hal_drive_enable: interrupt context. PORT: drive the enable output (set/reset register). */
void hal_drive_enable(bool on)
{
    g_template_regs.drive_enable_pin = on;
}

/* hal_drive_fault: interrupt context. PORT: read the fault input (mind its polarity). */
bool hal_drive_fault(void)
{
    return g_template_regs.drive_fault_pin;
}
