/* SPDX-License-Identifier: MIT */
/* hal_encoder.h for the board template: the linear encoder's quadrature counter. */
#include "hal/hal_encoder.h"

#include "board_template/board.h"

/* Boot context. PORT: clock the counter, quadrature mode x4, input filter, count from 0. */
void board_encoder_init(void)
{
    g_template_regs.encoder_counts = 0;
    g_template_regs.encoder_error = false;
}

/* hal_encoder_read: interrupt context. Latch the free-running count (int32_t, wrapping; a
 * 16-bit counter is extended in software); HAL_ENCODER_ERROR once per lost signal, quadrature
 * error or reader alarm, clearing the flag. PORT: read the counter register and its flag. */
hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    *counts = g_template_regs.encoder_counts;
    if (g_template_regs.encoder_error) {
        g_template_regs.encoder_error = false;
        return HAL_ENCODER_ERROR;
    }
    return HAL_ENCODER_OK;
}
