/* SPDX-License-Identifier: MIT */
/*
 * The nominal CAN bit timing from a controller's CAN clock (can_bit_timing.h). Boot-time code,
 * called by each board's CAN init; pure: no register, no state. Integer arithmetic only, every
 * product below 2^32 (1000 x 25 x 25 at most), every loop bounded by the constants of the header
 * and the limits (at most 18 x 128 steps for FDCAN's Phase_Seg2 range).
 *
 * The search follows the bit timing procedure of the manuals (SPRUHM8 "DCAN bit timing
 * configuration", RM0440 "FDCAN bit timing"): the bit time must be an integer multiple of the
 * CAN clock period, bit = Sync_Seg (1 tq) + TSEG1 + TSEG2, sample point at the end of TSEG1.
 */
#include "board_common/can_bit_timing.h"

#include <stddef.h>

bool can_bit_timing_compute(uint32_t clock_hz, uint32_t bitrate_bps, const can_bit_timing_limits_t *limits,
                            can_bit_timing_t *out)
{
    if (limits == NULL || out == NULL || bitrate_bps == 0u || clock_hz < bitrate_bps ||
        clock_hz % bitrate_bps != 0u) {
        return false; /* the rate must be hit exactly: no rounding of the prescaler */
    }
    const uint32_t div = clock_hz / bitrate_bps; /* brp x tq per bit */
    const uint32_t aim = CAN_BIT_TIMING_SAMPLE_PERMILLE;
    bool found = false;
    uint32_t best_err = 0u; /* |sample - aim| x n, per mille x tq: compared across n by cross-multiplying */
    uint32_t best_n = 1u;
    can_bit_timing_t best = {0u, 0u, 0u, 0u, 0u};
    for (uint32_t n = CAN_BIT_TIMING_TQ_MAX; n >= CAN_BIT_TIMING_TQ_MIN; --n) {
        if (div % n != 0u || div / n > (uint32_t)limits->brp_max) {
            continue;
        }
        for (uint32_t t2 = limits->tseg2_min; t2 <= (uint32_t)limits->tseg2_max && t2 + 2u <= n; ++t2) {
            const uint32_t t1 = n - 1u - t2;
            if (t1 < (uint32_t)limits->tseg1_min || t1 > (uint32_t)limits->tseg1_max) {
                continue;
            }
            const uint32_t sp_x = 1000u * (n - t2); /* sample point x n, per mille */
            const uint32_t aim_x = aim * n;
            const uint32_t err = (sp_x > aim_x) ? (sp_x - aim_x) : (aim_x - sp_x);
            /* strictly better only: n runs downwards, so a tie keeps the finer quantum */
            if (!found || err * best_n < best_err * n) {
                found = true;
                best_err = err;
                best_n = n;
                best.brp = (uint16_t)(div / n);
                best.tseg1_tq = (uint16_t)t1;
                best.tseg2_tq = (uint16_t)t2;
                best.sjw_tq = (uint16_t)((t2 < (uint32_t)limits->sjw_max) ? t2 : (uint32_t)limits->sjw_max);
                best.sample_permille = (uint16_t)(sp_x / n);
            }
        }
    }
    if (!found || best_err > CAN_BIT_TIMING_SAMPLE_TOL_PERMILLE * best_n || best.sjw_tq == 0u) {
        return false;
    }
    *out = best;
    return true;
}
