/* SPDX-License-Identifier: MIT */
/**
 * @file dac_code.h
 * @brief The analog command in volts to a DAC code: NaN -> 0 V (mid-scale), saturated at
 *        +-10 V, rounded to the nearest code, never above 4095. Both ports drive a 12-bit DAC
 *        behind a difference amplifier that maps mid-scale to 0 V and full scale to +-10 V (a
 *        board with another DAC or amplifier writes its own). Interrupt context
 *        (hal_drive_set_command): inline here, so the control path has no extra call, stays in
 *        the caller's section (RAM on C2000: .TI.ramfunc) and keeps its stack depth. Not part
 *        of the HAL: firmware/ never sees this header.
 */
#ifndef BOARD_COMMON_DAC_CODE_H
#define BOARD_COMMON_DAC_CODE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Saturation of the command, volts either side of 0. */
#define DAC_CODE_RANGE_V 10.0f
/** The code for 0 V (mid-scale of 12 bits). */
#define DAC_CODE_MID 2048.0f
/** Codes per volt: 2047 codes for 10 V (+10 V -> 4095, -10 V -> 1). */
#define DAC_CODE_PER_V 204.7f
/** The largest code of a 12-bit DAC. */
#define DAC_CODE_MAX 4095u

/** The 12-bit code for cmd_v. Interrupt context (pure). */
static inline uint16_t dac_code_from_v(float cmd_v)
{
    float v = cmd_v;
    if (!(v == v)) {
        v = 0.0f; /* NaN: zero command */
    }
    if (v > DAC_CODE_RANGE_V) {
        v = DAC_CODE_RANGE_V;
    }
    if (v < -DAC_CODE_RANGE_V) {
        v = -DAC_CODE_RANGE_V;
    }
    const float code = DAC_CODE_MID + v * DAC_CODE_PER_V + 0.5f;
    const uint32_t c = (uint32_t)code;
    return (uint16_t)((c > DAC_CODE_MAX) ? DAC_CODE_MAX : c);
}

#ifdef __cplusplus
}
#endif

#endif /* BOARD_COMMON_DAC_CODE_H */
