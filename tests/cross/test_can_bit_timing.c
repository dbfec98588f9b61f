/* SPDX-License-Identifier: MIT */
/*
 * cross.can_bit_timing: the one bit-timing computation every board's CAN uses
 * (boards/common, can_bit_timing.h). Both boards' clocks at the bus's 1 Mbit/s give the timings
 * worked out by hand; what cannot be hit exactly, or only with the sample point far from 80 %,
 * is refused with *out untouched; over a sweep of clocks and rates every accepted timing hits
 * the rate exactly, stays inside the controller's limits and puts the sample point within
 * 50 per mille of 80 %. The limits below are the field ranges of the two manuals, restated.
 */
#include <stdio.h>
#include <string.h>

#include "board_common/can_bit_timing.h"

static int g_checks, g_fail;
#define CHECK(cond, ...)                                 \
    do {                                                 \
        ++g_checks;                                      \
        if (!(cond)) {                                   \
            ++g_fail;                                    \
            printf("FAIL %s:%d: ", __FILE__, __LINE__); \
            printf(__VA_ARGS__);                         \
            printf("\n");                                \
        }                                                \
    } while (0)

/* SPRUHM8 CAN_BTR: BRPE:BRP 1..1024, TSEG1 2..16 tq, TSEG2 1..8 tq (2 here: the information
 * processing time may be up to 2 tq), SJW 1..4 tq. */
static const can_bit_timing_limits_t k_dcan = {1024u, 2u, 16u, 2u, 8u, 4u};
/* RM0440 FDCAN_NBTP: NBRP 1..512, NTSEG1 2..256 tq, NTSEG2 1..128 tq, NSJW 1..128 tq. */
static const can_bit_timing_limits_t k_fdcan = {512u, 2u, 256u, 1u, 128u, 128u};

static void check_timing(const char *what, uint32_t clock_hz, uint32_t bps, const can_bit_timing_limits_t *lim,
                         uint16_t brp, uint16_t t1, uint16_t t2, uint16_t sjw, uint16_t sp)
{
    can_bit_timing_t t;
    memset(&t, 0, sizeof t);
    const bool ok = can_bit_timing_compute(clock_hz, bps, lim, &t);
    CHECK(ok && t.brp == brp && t.tseg1_tq == t1 && t.tseg2_tq == t2 && t.sjw_tq == sjw && t.sample_permille == sp,
          "%s: %s brp %u tseg1 %u tseg2 %u sjw %u sample %u permille, want %u %u %u %u %u", what, ok ? "got" : "refused",
          (unsigned)t.brp, (unsigned)t.tseg1_tq, (unsigned)t.tseg2_tq, (unsigned)t.sjw_tq, (unsigned)t.sample_permille,
          (unsigned)brp, (unsigned)t1, (unsigned)t2, (unsigned)sjw, (unsigned)sp);
}

static void check_refused(const char *what, uint32_t clock_hz, uint32_t bps, const can_bit_timing_limits_t *lim)
{
    can_bit_timing_t t;
    memset(&t, 0xA5, sizeof t);
    can_bit_timing_t before;
    memcpy(&before, &t, sizeof t);
    const bool ok = can_bit_timing_compute(clock_hz, bps, lim, &t);
    CHECK(!ok && memcmp(&t, &before, sizeof t) == 0, "%s: not refused, or *out written (brp %u)", what, (unsigned)t.brp);
}

int main(void)
{
    CHECK(BOARD_CAN_BITRATE_BPS == 1000000u, "the bus runs at 1 Mbit/s on every board");
    /* the two boards at the bus's rate (the same values their register tests check); at 200 MHz
     * 20 and 10 tq per bit both give 80 %: the tie keeps the finer quantum, 20 tq */
    check_timing("F28379D DCAN, 200 MHz", 200000000u, BOARD_CAN_BITRATE_BPS, &k_dcan, 10u, 15u, 4u, 4u, 800u);
    check_timing("STM32G474 FDCAN, 170 MHz", 170000000u, BOARD_CAN_BITRATE_BPS, &k_fdcan, 17u, 7u, 2u, 2u, 800u);
    /* 20 x 20 tq (80 %) beats 16 x 25 tq, where TSEG1 <= 16 leaves 17/25 = 68 % */
    check_timing("DCAN 500 kbit/s", 200000000u, 500000u, &k_dcan, 20u, 15u, 4u, 4u, 800u);
    /* 8 MHz: 8 tq of 1 clock, the one split; Phase_Seg2 >= 2 puts the sample point at 75 %, the edge */
    check_timing("DCAN 1 Mbit/s, 8 MHz", 8000000u, BOARD_CAN_BITRATE_BPS, &k_dcan, 1u, 5u, 2u, 2u, 750u);
    /* FDCAN's SJW is as wide as Phase_Seg2: 80 MHz, 20 tq x 4 */
    check_timing("FDCAN 1 Mbit/s, 80 MHz", 80000000u, BOARD_CAN_BITRATE_BPS, &k_fdcan, 4u, 15u, 4u, 4u, 800u);

    check_refused("7 MHz: fewer than 8 tq per bit", 7000000u, BOARD_CAN_BITRATE_BPS, &k_dcan);
    check_refused("201 MHz: not a whole multiple of the rate", 201000000u, BOARD_CAN_BITRATE_BPS, &k_dcan);
    check_refused("25 MHz on DCAN: 25 tq, TSEG1 <= 16: 68 %", 25000000u, BOARD_CAN_BITRATE_BPS, &k_dcan);
    const can_bit_timing_limits_t small_brp = {4u, 2u, 16u, 2u, 8u, 4u};
    check_refused("prescaler beyond the limit", 200000000u, BOARD_CAN_BITRATE_BPS, &small_brp);
    const can_bit_timing_limits_t no_sjw = {1024u, 2u, 16u, 2u, 8u, 0u};
    check_refused("no SJW", 200000000u, BOARD_CAN_BITRATE_BPS, &no_sjw);
    check_refused("rate 0", 200000000u, 0u, &k_dcan);
    check_refused("clock below the rate", 500000u, BOARD_CAN_BITRATE_BPS, &k_dcan);
    check_refused("no limits", 200000000u, BOARD_CAN_BITRATE_BPS, NULL);
    CHECK(!can_bit_timing_compute(200000000u, BOARD_CAN_BITRATE_BPS, &k_dcan, NULL), "no output: refused");

    /* every accepted timing of a sweep: exact rate, inside the limits, sample point near 80 % */
    static const uint32_t clocks_mhz[] = {8u, 10u, 16u, 20u, 24u, 32u, 40u, 48u, 60u, 64u, 80u, 100u, 120u, 150u, 160u, 170u, 200u};
    static const uint32_t rates[] = {125000u, 250000u, 500000u, 800000u, 1000000u};
    const can_bit_timing_limits_t *lims[] = {&k_dcan, &k_fdcan};
    int accepted = 0, refused = 0;
    for (size_t l = 0; l < 2u; ++l) {
        const can_bit_timing_limits_t *lim = lims[l];
        for (size_t c = 0; c < sizeof clocks_mhz / sizeof clocks_mhz[0]; ++c) {
            for (size_t r = 0; r < sizeof rates / sizeof rates[0]; ++r) {
                const uint32_t clock_hz = clocks_mhz[c] * 1000000u;
                can_bit_timing_t t;
                if (!can_bit_timing_compute(clock_hz, rates[r], lim, &t)) {
                    ++refused;
                    continue;
                }
                ++accepted;
                const uint32_t n = 1u + t.tseg1_tq + t.tseg2_tq;
                const uint32_t sp = 1000u * (1u + t.tseg1_tq) / n;
                const bool ok = (uint64_t)rates[r] * t.brp * n == clock_hz && n >= 8u && n <= 25u && t.brp >= 1u &&
                                t.brp <= lim->brp_max && t.tseg1_tq >= lim->tseg1_min && t.tseg1_tq <= lim->tseg1_max &&
                                t.tseg2_tq >= lim->tseg2_min && t.tseg2_tq <= lim->tseg2_max && t.sjw_tq >= 1u &&
                                t.sjw_tq <= t.tseg2_tq && t.sjw_tq <= lim->sjw_max && t.sample_permille == sp &&
                                sp >= 750u && sp <= 850u;
                CHECK(ok, "%s %u MHz %u bit/s: brp %u tseg1 %u tseg2 %u sjw %u sample %u", l == 0 ? "DCAN" : "FDCAN",
                      (unsigned)clocks_mhz[c], (unsigned)rates[r], (unsigned)t.brp, (unsigned)t.tseg1_tq,
                      (unsigned)t.tseg2_tq, (unsigned)t.sjw_tq, (unsigned)t.sample_permille);
            }
        }
    }
    CHECK(accepted > 100 && refused > 0, "sweep: %d accepted, %d refused", accepted, refused);
    printf("can bit timing: %d checks, %d failures (sweep: %d timings accepted, %d refused)\n", g_checks, g_fail,
           accepted, refused);
    return g_fail == 0 ? 0 : 1;
}
