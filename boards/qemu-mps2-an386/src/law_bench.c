/* SPDX-License-Identifier: MIT */
/*
 * Law (18) alone, for the instruction counts: the drive's default gains and the paper's model,
 * N = 100 (the session's tracking period), N + 2 warm-up steps so the law runs at lag N, then
 * PIL_LAW_STEPS measured steps. A step is what the interrupt does with the law: compute, clamp,
 * record. The counter (tests/pil/pil_count.c) counts smrc_arx_compute and smrc_arx_record from
 * entry to return, callees included.
 */
#include <stdint.h>

#include "board_qemu/qemu_board.h"
#include "servo/fmath.h"
#include "servo/smrc_arx.h"

#define PIL_LAW_N 100
#define PIL_LAW_STEPS 16

static float g_law_hist[SMRC_ARX_HIST_FLOATS(PIL_LAW_N)];
static smrc_arx_t g_law;
static volatile float g_law_sink;

static float law_input(int32_t k)
{
    return 0.01f * fmath_sin_turns((float)(k % 97) / 97.0f);
}

__attribute__((noinline)) static int32_t pil_law_step(int32_t k)
{
    const float y = law_input(k);
    float u = 0.0f;
    const servo_err_t err = smrc_arx_compute(&g_law, y, 0.0f, 0.0f, &u);
    u = fmath_clamp(u, -10.0f, 10.0f);
    smrc_arx_record(&g_law, y, 0.0f, u);
    g_law_sink = u;
    return (err == SERVO_OK) ? 0 : 1;
}

int32_t pil_law_bench(void)
{
    const smrc_arx_config_t c = {-0.8699f, -0.1301f, 0.5099f, 0.1952f, -0.5f, 1.0f,
                                 {{0.8f, 0.005f, 0.01f}, 0.0f, PIL_LAW_N, 0.0f, (int32_t)SMRC_Q_OFF,
                                  (int32_t)SMRC_INTERP_LINEAR}};
    if (smrc_arx_init(&g_law, &c, g_law_hist, (int32_t)(sizeof g_law_hist / sizeof g_law_hist[0])) != SERVO_OK) {
        return PIL_EXIT_LAW_BENCH;
    }
    int32_t bad = 0;
    for (int32_t k = 0; k < PIL_LAW_N + 2 + PIL_LAW_STEPS; ++k) {
        bad += pil_law_step(k);
    }
    return (bad == 0 && g_law.tick.lag == PIL_LAW_N) ? 0 : PIL_EXIT_LAW_BENCH;
}
