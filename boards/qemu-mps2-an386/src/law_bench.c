/* SPDX-License-Identifier: MIT */
/*
 * Law (18) alone, for the instruction counts: the drive's default gains and the paper's model,
 * N = 100 (the session's tracking period), N + 2 warm-up steps so the law runs at lag N, then
 * PIL_LAW_STEPS measured steps. A step is what the interrupt does with the law: compute, clamp,
 * record. The counter (tests/pil/pil_count.c) counts smrc_arx_compute and smrc_arx_record from
 * entry to return, callees included. The bench calls the law through pointers it reads at each
 * call (k_bench): under the image's whole-program optimisation (-flto) a direct call could be
 * inlined into the bench or made to a copy specialised for its constant arguments, and the count
 * would not be of the law's own function.
 */
#include <stdint.h>

#include "board_qemu/qemu_board.h"
#include "servo/fmath.h"
#include "servo/smrc_arx.h"
#include "servo/smrc_pp.h"
#include "servo/smrc_pp_design.h"

#define PIL_LAW_N 100
#define PIL_LAW_STEPS 16

/* (y, u) per sample, N + 1 + the Q filter's extra samples: room for both laws' rings. */
static float g_law_hist[SMRC_ARX_HIST_FLOATS(PIL_LAW_N) + (2 * SMRC_PERIOD_EXTRA_MAX)];
static smrc_arx_t g_law;
static volatile float g_law_sink;

typedef struct {
    servo_err_t (*arx_compute)(smrc_arx_t *st, float y, float r, float r_next, float *u_req);
    void (*arx_record)(smrc_arx_t *st, float y, float r, float u_applied);
    servo_err_t (*pp_compute)(smrc_pp_t *st, float y, float r, float r_next, float *u_req);
    void (*pp_record)(smrc_pp_t *st, float y, float r, float u_applied);
} pil_bench_fns_t;
static const volatile pil_bench_fns_t k_bench = {smrc_arx_compute, smrc_arx_record, smrc_pp_compute,
                                                 smrc_pp_record};

static float law_input(int32_t k)
{
    return 0.01f * fmath_sin_turns((float)(k % 97) / 97.0f);
}

__attribute__((noinline)) static int32_t pil_law_step(int32_t k)
{
    const float y = law_input(k);
    float u = 0.0f;
    const servo_err_t err = k_bench.arx_compute(&g_law, y, 0.0f, 0.0f, &u);
    u = fmath_clamp(u, -10.0f, 10.0f);
    k_bench.arx_record(&g_law, y, 0.0f, u);
    g_law_sink = u;
    return (err == SERVO_OK) ? 0 : 1;
}

/* smrc_pp (issue 17) on the 6 kg carriage's identified ARX(3,3) model (servo_sim identify
 * --plant pmslm --axis mass_kg=6: zeros -0.862, 0.402), surfaces from the design step run here
 * on the target, N = 100; first the paper's read, then the design's Q filter (fir9). Each run:
 * PIL_PP_WARM steps to engage lag N, then PIL_LAW_STEPS measured (tests/pil/pil_counts.py takes
 * the two blocks of top-level smrc_pp_compute / smrc_pp_record calls). */
#define PIL_PP_WARM 120
static smrc_pp_t g_pp;

__attribute__((noinline)) static int32_t pil_pp_step(int32_t k)
{
    const float y = law_input(k);
    float u = 0.0f;
    const servo_err_t err = k_bench.pp_compute(&g_pp, y, 0.0f, 0.0f, &u);
    u = fmath_clamp(u, -10.0f, 10.0f);
    k_bench.pp_record(&g_pp, y, 0.0f, u);
    g_law_sink = u;
    return (err == SERVO_OK) ? 0 : 1;
}

static int32_t pil_pp_bench(int32_t q_filter)
{
    const smrc_pp_model_t m = {3, 3, {-1.3781333f, 0.451647418f, -0.0735219912f, 0.0f},
                               {0.389297093f, 0.179210157f, -0.134910302f, 0.0f}};
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    smrc_pp_design_t d;
    if (smrc_pp_design(&m, 0.01f, &spec, &d) != SERVO_OK || d.use_arx != 0) {
        return PIL_EXIT_LAW_BENCH;
    }
    const smrc_gains_t g = {{0.8f, 0.005f, 0.01f}, 0.0f, PIL_LAW_N, 0.0f, q_filter,
                            (int32_t)SMRC_INTERP_LINEAR};
    smrc_pp_config_t c;
    smrc_pp_config_make(&m, &d, &g, &c);
    c.gains.q_filter = q_filter; /* the bench measures both reads, whatever the design chose */
    if (smrc_pp_init(&g_pp, &c, g_law_hist, (int32_t)(sizeof g_law_hist / sizeof g_law_hist[0])) != SERVO_OK) {
        return PIL_EXIT_LAW_BENCH;
    }
    int32_t bad = 0;
    for (int32_t k = 0; k < PIL_PP_WARM + PIL_LAW_STEPS; ++k) {
        bad += pil_pp_step(k);
    }
    return (bad == 0 && g_pp.tick.lag == PIL_LAW_N) ? 0 : PIL_EXIT_LAW_BENCH;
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
    if (bad != 0 || g_law.tick.lag != PIL_LAW_N) {
        return PIL_EXIT_LAW_BENCH;
    }
    const int32_t e1 = pil_pp_bench((int32_t)SMRC_Q_OFF);
    return (e1 != 0) ? e1 : pil_pp_bench((int32_t)SMRC_Q_FIR9);
}
