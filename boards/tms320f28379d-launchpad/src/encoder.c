/* SPDX-License-Identifier: MIT */
/*
 * hal_encoder.h on eQEP1: quadrature count (x4) in the 32-bit position counter QPOSCNT,
 * free-running (PCRM = reset on QPOSMAX = 0xFFFFFFFF: the count wraps as an int32_t does),
 * index latched into QPOSILAT on its rising edge. A quadrature phase error (both edges at
 * once: a lost or noisy signal) or a position counter error is reported once as
 * HAL_ENCODER_ERROR and cleared; the drive latches the fault.
 */
#include "hal/hal_encoder.h"

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

#define QEP_ERRORS (EQEP_QFLG_PCE | EQEP_QFLG_PHE)

void board_encoder_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR4_OFS) |= UINT32_C(0x00000001); /* EQEP1 */
    F28_EDIS;
    board_gpio_mux(F28_PIN_EQEP1A, 1u);
    board_gpio_mux(F28_PIN_EQEP1B, 1u);
    board_gpio_mux(F28_PIN_EQEP1I, 5u);
    F28_REG16(EQEP1_BASE + EQEP_QEPCTL_OFS) = 0x0000u;
    F28_REG16(EQEP1_BASE + EQEP_QDECCTL_OFS) = 0x0000u;           /* QSRC = 00: quadrature */
    F28_REG32(EQEP1_BASE + EQEP_QPOSINIT_OFS) = UINT32_C(0x00000000);
    F28_REG32(EQEP1_BASE + EQEP_QPOSMAX_OFS) = UINT32_C(0xFFFFFFFF);
    F28_REG32(EQEP1_BASE + EQEP_QPOSCNT_OFS) = UINT32_C(0x00000000);
    F28_REG16(EQEP1_BASE + EQEP_QEINT_OFS) = 0x0000u;             /* polled: no interrupt */
    F28_REG16(EQEP1_BASE + EQEP_QCLR_OFS) = 0x0FFFu;
    F28_REG16(EQEP1_BASE + EQEP_QEPCTL_OFS) =
        (uint16_t)(EQEP_QEPCTL_FREE_SOFT | EQEP_QEPCTL_PCRM_MAX | EQEP_QEPCTL_IEL_RISE | EQEP_QEPCTL_QPEN);
}

hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    *counts = (int32_t)F28_REG32(EQEP1_BASE + EQEP_QPOSCNT_OFS);
    const uint16_t err = (uint16_t)(F28_REG16(EQEP1_BASE + EQEP_QFLG_OFS) & QEP_ERRORS);
    if (err != 0u) {
        F28_REG16(EQEP1_BASE + EQEP_QCLR_OFS) = err;
        return HAL_ENCODER_ERROR;
    }
    return HAL_ENCODER_OK;
}
