/* SPDX-License-Identifier: MIT */
/*
 * Control-step cost of the core laws, for callgrind: `bench_step LAW N TICKS` runs N + 2
 * warm-up ticks (so a period of history exists and the law runs with lag N), then TICKS ticks
 * inside bench_measured(), the only function callgrind collects
 * (--toggle-collect=bench_measured). A tick = compute + clamp + record, what the control
 * interrupt does with the law; the inputs are precomputed so their cost is not counted.
 * LAW: smrc2 (general law (4), n = 2), smc2 (the same with N = 1), arx (law (18), y/u ring),
 * arx-smc (law (18) with N = 1); with a filtered period read (smrc_period.h): arx-fir3,
 * arx-fir13 (Q filter, whole N), arx-fir13-frac and smrc2-fir13-frac (fir13 and a period of
 * N + 1/3 ticks read by cubic interpolation).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"
#include "servo/smrc.h"
#include "servo/smrc_arx.h"

static float g_hist[SMRC_HIST_FLOATS(SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX, 2) +
                    SMRC_ARX_HIST_FLOATS(SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX)];
static smrc_t g_smrc;
static smrc_arx_t g_arx;
static int g_use_arx;
static volatile float g_sink;
#define BENCH_TICKS_MAX 100000L
static float g_in[SERVO_N_MAX + 3 + SMRC_PERIOD_EXTRA_MAX + BENCH_TICKS_MAX + 1];

/* A deterministic input that keeps the law busy (not constant, never non-finite). */
static float input_at(long k)
{
    return 0.01f * fmath_sin_turns((float)(k % 397) / 397.0f);
}

static void bench_ticks(long from, long ticks)
{
    for (long k = from; k < from + ticks; ++k) {
        const float y = g_in[k];
        float u = 0.0f;
        if (g_use_arx) {
            (void)smrc_arx_compute(&g_arx, y, 0.0f, 0.0f, &u);
            u = fmath_clamp(u, -10.0f, 10.0f);
            smrc_arx_record(&g_arx, y, 0.0f, u);
        } else {
            const float x[2] = {y, g_in[k + 1]};
            (void)smrc_compute(&g_smrc, x, &u);
            u = fmath_clamp(u, -10.0f, 10.0f);
            smrc_record(&g_smrc, x, u);
        }
        g_sink = u;
    }
}

__attribute__((noinline)) void bench_measured(long from, long ticks)
{
    bench_ticks(from, ticks);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: bench_step smrc2|smc2|arx|arx-smc|arx-fir3|arx-fir13|arx-fir13-frac|"
                        "smrc2-fir13-frac N TICKS\n");
        return 2;
    }
    const char *law = argv[1];
    const long n = strtol(argv[2], NULL, 10);
    const long ticks = strtol(argv[3], NULL, 10);
    if (n < 1 || n > SERVO_N_MAX || ticks < 1 || ticks > BENCH_TICKS_MAX) {
        fprintf(stderr, "bench_step: N in 1..%d, TICKS in 1..%ld\n", SERVO_N_MAX,
                BENCH_TICKS_MAX);
        return 2;
    }
    for (long k = 0; k < (long)(sizeof g_in / sizeof g_in[0]); ++k) {
        g_in[k] = input_at(k);
    }
    smrc_gains_t gains = {{0.8f, 0.005f, 0.01f}, 0.0f, (int32_t)n, 0.0f, (int32_t)SMRC_Q_OFF,
                          (int32_t)SMRC_INTERP_LINEAR};
    /* The filtered reads (N = 1 has no period memory: the paper's read there). */
    if (n > 1 && strstr(law, "-fir3") != NULL) {
        gains.q_filter = (int32_t)SMRC_Q_FIR3;
    } else if (n > 1 && strstr(law, "-fir13") != NULL) {
        gains.q_filter = (int32_t)SMRC_Q_FIR13;
    } else {
        /* the paper's read */
    }
    if (n > 1 && strstr(law, "-frac") != NULL) {
        gains.period_frac = 1.0f / 3.0f;
        gains.interp = (int32_t)SMRC_INTERP_CUBIC;
    }
    servo_err_t err;
    if (strcmp(law, "arx") == 0 || strcmp(law, "arx-smc") == 0 || strncmp(law, "arx-fir", 7) == 0) {
        smrc_arx_config_t c = {-0.8699f, -0.1301f, 0.5099f, 0.1952f, -0.5f, 1.0f, gains};
        if (strcmp(law, "arx-smc") == 0) {
            c.gains.period_n = 1;
        }
        g_use_arx = 1;
        err = smrc_arx_init(&g_arx, &c, g_hist, (int32_t)(sizeof g_hist / sizeof g_hist[0]));
    } else if (strcmp(law, "smrc2") == 0 || strcmp(law, "smc2") == 0 ||
               strcmp(law, "smrc2-fir13-frac") == 0) {
        smrc_config_t c;
        memset(&c, 0, sizeof c);
        c.n = 2;
        c.a[0][1] = 1.0f; /* the paper's error model */
        c.a[1][0] = 0.1301f;
        c.a[1][1] = 0.8699f;
        c.b[1] = 0.5099f;
        c.c[0] = -0.5f;
        c.c[1] = 1.0f;
        c.gains = gains;
        if (strcmp(law, "smc2") == 0) {
            c.gains.period_n = 1;
        }
        err = smrc_init(&g_smrc, &c, g_hist, (int32_t)(sizeof g_hist / sizeof g_hist[0]));
    } else {
        fprintf(stderr, "bench_step: unknown law '%s'\n", law);
        return 2;
    }
    if (err != SERVO_OK) {
        fprintf(stderr, "bench_step: init refused: %s\n", servo_err_name(err));
        return 2;
    }
    bench_ticks(0, n + 2 + SMRC_PERIOD_EXTRA_MAX); /* warm-up: a full ring, not collected */
    bench_measured(n + 2 + SMRC_PERIOD_EXTRA_MAX, ticks);
    const int lag = g_use_arx ? (int)g_arx.tick.lag : (int)smrc_lag(&g_smrc);
    printf("{\"law\": \"%s\", \"N\": %ld, \"ticks\": %ld, \"lag\": %d}\n", law, n, ticks, lag);
    return 0;
}
