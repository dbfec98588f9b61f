/* SPDX-License-Identifier: MIT */
/**
 * @file can_bit_timing.h
 * @brief The bus's one bit rate and the nominal bit timing every board port derives from it:
 *        a pure function of the controller's CAN clock and its field limits. Each port packs
 *        the result into its own register (DCAN CAN_BTR with BRPE on the F28379D, FDCAN NBTP on
 *        the STM32G474). Boot-time code of the board folders; C28x-safe (no 8-bit types, no
 *        float, 32-bit products only). Not part of the HAL: firmware/ never sees this header.
 */
#ifndef BOARD_COMMON_CAN_BIT_TIMING_H
#define BOARD_COMMON_CAN_BIT_TIMING_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The bit rate of every board's CAN (and of the README's `ip link ... bitrate`). */
#define BOARD_CAN_BITRATE_BPS UINT32_C(1000000)

/** The sample point aimed at, in per mille of the bit: 80 %, the usual compromise between the
 *  propagation delay (before it) and the phase margin for resynchronisation (after it). */
#define CAN_BIT_TIMING_SAMPLE_PERMILLE 800u
/** A timing whose best sample point is further than this from the aim is refused. */
#define CAN_BIT_TIMING_SAMPLE_TOL_PERMILLE 50u
/** Time quanta per bit searched: 8..25, the range every classic CAN controller holds (ISO 11898-1;
 *  SPRUHM8 DCAN: "the bit time may consist of 8 to 25 time quanta"). */
#define CAN_BIT_TIMING_TQ_MIN 8u
#define CAN_BIT_TIMING_TQ_MAX 25u

/** What one controller can hold, in functional values (time quanta, divider), not field codes. */
typedef struct {
    uint16_t brp_max;    /**< largest prescaler (DCAN BRPE:BRP 1024, FDCAN NBRP 512) */
    uint16_t tseg1_min;  /**< Prop_Seg + Phase_Seg1, tq */
    uint16_t tseg1_max;
    uint16_t tseg2_min;  /**< Phase_Seg2, tq: at least the controller's information processing time */
    uint16_t tseg2_max;
    uint16_t sjw_max;    /**< synchronisation jump width, tq */
} can_bit_timing_limits_t;

/** One nominal bit timing, functional values: bit = (1 + tseg1_tq + tseg2_tq) tq, tq = brp / clock. */
typedef struct {
    uint16_t brp;              /**< prescaler, 1..brp_max */
    uint16_t tseg1_tq;         /**< Prop_Seg + Phase_Seg1 */
    uint16_t tseg2_tq;         /**< Phase_Seg2 */
    uint16_t sjw_tq;           /**< min(tseg2_tq, sjw_max): the widest the phase segments allow */
    uint16_t sample_permille;  /**< (1 + tseg1_tq) / bit, rounded down */
} can_bit_timing_t;

/**
 * The timing for bitrate_bps from a CAN clock of clock_hz: the bit rate exactly
 * (clock_hz = bitrate_bps x brp x tq per bit), 8..25 tq per bit, the sample point nearest
 * CAN_BIT_TIMING_SAMPLE_PERMILLE (ties: more tq per bit, the finer resynchronisation), SJW as wide
 * as the limits and Phase_Seg2 allow. False, and *out untouched, when no such timing exists: a
 * rate the clock cannot divide to exactly, a prescaler or segment beyond the limits, or a sample
 * point further than CAN_BIT_TIMING_SAMPLE_TOL_PERMILLE from the aim. Any context (pure).
 */
bool can_bit_timing_compute(uint32_t clock_hz, uint32_t bitrate_bps, const can_bit_timing_limits_t *limits,
                            can_bit_timing_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_COMMON_CAN_BIT_TIMING_H */
