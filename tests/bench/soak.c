/* SPDX-License-Identifier: MIT */
/*
 * Soak: STEPS control ticks of tracking on the paper plant (host_sim/plant/src/plant_paper.c) with the
 * firmware's tracking law (18) (smrc_arx), configured, banded and metered exactly as the drive
 * does it: params_defaults -> servo_derive_tracking -> servo_derive (law, band_trk_mm,
 * band_smc_mm, meter_window), then per tick compute, clamp, record, band_monitor_update,
 * dist_meter_update, with the monitors restarted on a change of lag (servo_isr_monitors).
 *
 *   soak [--steps N] [--sample-every N] [--rss-every N] [--seed S] [--check-rss]
 *
 * Path: r = 20 sin(2 pi k / 400) mm (0.25 Hz at 100 Hz, N = 400). Encoder: 5 um counts, each
 * reading with bounded noise (u1 + u2 - 1) counts (triangular on [-1, 1], sd 0.41 counts).
 * Disturbance w[k] (mm, the plant's equation input):
 *   periodic:   2 sin(2 pi k / N) + 0.1 sq(k)      (the paper's xi with its square wave made
 *                                                  periodic: what the repetitive law removes)
 *   drift:      0.5 sin(2 pi k / T1), T1 = 3.7e6  (slow: 3e-4 mm change per period at most)
 *   alternating (-1)^(k / N) B(k), B(k) = 0.15 (1 - cos(2 pi k / T2)) / 2, T2 = 1.3e6: under the
 *               lag-N law it enters as d = +-2 B, so the disturbance drifts slowly from inside
 *               Delta = 0.2 to 1.5 Delta and back (the meter sees both).
 *
 * Checks (exit status 1 when one fails):
 *   1. every tick: u, s and the plant state finite, and the law never refuses (no NaN);
 *   2. band: whenever a closed meter window certifies the disturbance inside Delta (every sample
 *      valid, |mid - d*| + Delta_meas <= Delta: then |d - d*| <= Delta for each of its d), no
 *      tick of it leaves the band: |s[k-1]| <= band and |s[k]| > band (QSM invariance: s[k] =
 *      target(s[k-1]) + d[k-1], the measured d being exactly that difference). Violations: 0;
 *   3. repetitive memory: every --sample-every ticks, the stored u over the last period is
 *      compared with the plant inverse of the path and of the disturbance (u_P, the periodic
 *      solution of b1 u[k] + b2 u[k-1] = r[k+1] + a1 r[k] + a2 r[k-1] - w_periodic[k], minus
 *      (drift + alternating)/(b1 + b2)): RMS deviation <= RING_DEV_RMS_MAX and |mean deviation|
 *      <= RING_DEV_MEAN_MAX, every stored u finite;
 *   4. with --check-rss: VmRSS (/proc/self/status) the same at every --rss-every sample after
 *      the first (warm-up).
 * Reported, never asserted: steps per second (wall clock).
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "servo/app/band_monitor.h"
#include "servo/app/dist_meter.h"
#include "servo/app/params.h"
#include "servo/app/servo_derive.h"
#include "servo/fmath.h"
#include "servo/smrc_arx.h"
#include "sim/plant.h"

#define SOAK_RATE_HZ 100
#define SOAK_N 400
#define SOAK_AMP_MM 20.0f
#define SOAK_FREQ_HZ 0.25f
#define SOAK_RES_MM 0.005
#define SOAK_NOISE_COUNTS 1.0
#define SOAK_DRIFT_MM 0.5
#define SOAK_DRIFT_T 3700000 /* ticks; not a divisor of the sampling, so samples see every phase */
#define SOAK_ALT_MM 0.15
#define SOAK_ALT_T 1300000
#define SOAK_PI 3.14159265358979323846

/*
 * Bounds of the stored period against the plant inverse (V). What legitimately separates them:
 * the encoder noise, which the law turns into command through 1/b1 and 1/(c2 b1) (about 2 V per
 * mm) on some eight sample terms of +-1 count (5 um): at most 8 x 0.005 x 2 = 0.08 V per tick,
 * RMS well below that; and the transient after each flip of the alternating part (d steps by
 * up to 4 B = 0.6 mm; the reaching law settles in a few ticks at rho = 0.8, so a few of the
 * period's 400 samples carry up to 0.6 / b1 = 1.2 V): RMS over the period below
 * 1.2 sqrt(4 / 400) = 0.12 V. Hence 0.25 V RMS (about twice the sum); the mean, which a drifting
 * memory would move, within 0.05 V. A memory that integrated the noise (a random walk of
 * 0.02 V per period) would leave these bounds within 10^3 periods; the long run has 2.5 x 10^5.
 */
#define RING_DEV_RMS_MAX 0.25
#define RING_DEV_MEAN_MAX 0.05

#define SOAK_MEM_SAMPLES_MAX 1000
#define SOAK_RSS_SAMPLES_MAX 1000

static float g_store[SMRC_ARX_HIST_FLOATS(SERVO_N_MAX) + 64];
static double g_up[SOAK_N]; /* u_P by phase */
static float g_ref[SOAK_N]; /* r by phase (float, exactly periodic) */

typedef struct {
    int64_t k;
    double mean_u, rms_u, dev_mean, dev_rms, dev_max;
} mem_sample_t;

static mem_sample_t g_mem[SOAK_MEM_SAMPLES_MAX];
static long g_rss[SOAK_RSS_SAMPLES_MAX];
static int64_t g_rss_k[SOAK_RSS_SAMPLES_MAX];

static uint64_t g_rng;

static double rng_uniform(void)
{
    /* xorshift64*: deterministic for a seed, the same on every host */
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    return (double)((g_rng * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static double w_periodic(int64_t k)
{
    const int32_t ph = (int32_t)(k % SOAK_N);
    const double sine = 2.0 * (double)fmath_sin_turns((float)ph / (float)SOAK_N);
    const double sign = ((k / 20) % 2 == 0) ? 1.0 : -1.0;
    const double sgn = ((double)(k % 20) - 9.5 > 0.0) ? 1.0 : -1.0;
    return sine + 0.1 * sign * (0.7 * sgn + 0.3);
}

static double w_aperiodic(int64_t k)
{
    /* Phases reduced in integers first: the arguments stay in [0, 2 pi) over any run. */
    const double drift =
        SOAK_DRIFT_MM * sin(2.0 * SOAK_PI * (double)(k % SOAK_DRIFT_T) / (double)SOAK_DRIFT_T);
    const double b =
        SOAK_ALT_MM * 0.5 * (1.0 - cos(2.0 * SOAK_PI * (double)(k % SOAK_ALT_T) / (double)SOAK_ALT_T));
    const double alt = ((k / SOAK_N) % 2 == 0) ? b : -b;
    return drift + alt;
}

static long rss_kb(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (f == NULL) {
        return -1;
    }
    char line[256];
    long kb = -1;
    while (fgets(line, sizeof line, f) != NULL) {
        if (strncmp(line, "VmRSS:", 6) == 0) {
            kb = strtol(line + 6, NULL, 10);
            break;
        }
    }
    fclose(f);
    return kb;
}

static int64_t arg_i64(const char *s)
{
    char *end = NULL;
    const double v = strtod(s, &end); /* accepts 1e8 */
    if (end == s || *end != '\0' || !(v >= 1.0) || v > 9.0e18) {
        fprintf(stderr, "soak: '%s' is not a positive count\n", s);
        exit(2);
    }
    return (int64_t)v;
}

int main(int argc, char **argv)
{
    int64_t steps = 100000000;
    int64_t sample_every = 1000000;
    int64_t rss_every = 10000000;
    uint64_t seed = 1;
    int check_rss = 0;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--steps") == 0 && i + 1 < argc) {
            steps = arg_i64(argv[++i]);
        } else if (strcmp(argv[i], "--sample-every") == 0 && i + 1 < argc) {
            sample_every = arg_i64(argv[++i]);
        } else if (strcmp(argv[i], "--rss-every") == 0 && i + 1 < argc) {
            rss_every = arg_i64(argv[++i]);
        } else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
            seed = (uint64_t)arg_i64(argv[++i]);
        } else if (strcmp(argv[i], "--check-rss") == 0) {
            check_rss = 1;
        } else {
            fprintf(stderr, "usage: soak [--steps N] [--sample-every N] [--rss-every N] "
                            "[--seed S] [--check-rss]\n");
            return 2;
        }
    }
    if (steps / sample_every > SOAK_MEM_SAMPLES_MAX || steps / rss_every > SOAK_RSS_SAMPLES_MAX) {
        fprintf(stderr, "soak: at most %d samples of each kind\n", SOAK_MEM_SAMPLES_MAX);
        return 2;
    }
    g_rng = seed * 0x9E3779B97F4A7C15ull + 1u;
    /* Touch the sample tables now: pages first written mid-run would show as RSS growth. */
    memset(g_mem, 0, sizeof g_mem);
    memset(g_rss, 0, sizeof g_rss);
    memset(g_rss_k, 0, sizeof g_rss_k);

    /* The drive's own derivation of the tracking law, its bands and the meter window. */
    servo_params_t p;
    params_defaults(&p);
    servo_trk_req_t trk;
    memset(&trk, 0, sizeof trk);
    servo_err_t err = servo_derive_tracking(&p, SOAK_RATE_HZ, SOAK_AMP_MM, SOAK_FREQ_HZ, 0.0f, &trk);
    if (err != SERVO_OK || trk.n != SOAK_N) {
        fprintf(stderr, "soak: tracking request refused: %s\n", servo_err_name(err));
        return 2;
    }
    static servo_rt_t rt;
    servo_derive(&p, &trk, SOAK_RATE_HZ, &rt);
    static smrc_arx_t law;
    err = smrc_arx_init(&law, &rt.trk, g_store, (int32_t)(sizeof g_store / sizeof g_store[0]));
    if (err != SERVO_OK) {
        fprintf(stderr, "soak: law refused: %s\n", servo_err_name(err));
        return 2;
    }
    band_monitor_t bm;
    band_monitor_init(&bm, rt.band_m);
    dist_meter_t meter;
    dist_meter_init(&meter, rt.meter_window);
    const float dstar = rt.trk.gains.dstar;
    const float big_delta = p.big_delta_mm;

    plant_t plant;
    plant_paper_t pm;
    plant_paper_init(&plant, &pm);

    /* The path by phase, and u_P: the periodic solution of the plant inverse (|b2/b1| < 1, so
     * iterating the recursion over 60 periods converges to double rounding). */
    for (int32_t j = 0; j < SOAK_N; ++j) {
        g_ref[j] = SOAK_AMP_MM * fmath_sin_turns((float)j / (float)SOAK_N);
    }
    {
        double u = 0.0;
        for (int32_t rep = 0; rep < 60; ++rep) {
            for (int32_t j = 0; j < SOAK_N; ++j) {
                const double r1 = g_ref[(j + 1) % SOAK_N];
                const double r0 = g_ref[j];
                const double rm = g_ref[(j + SOAK_N - 1) % SOAK_N];
                const double rhs = r1 + pm.a1 * r0 + pm.a2 * rm - w_periodic(j);
                u = (rhs - pm.b2 * u) / pm.b1;
                g_up[j] = u;
            }
        }
    }
    const double b_sum = pm.b1 + pm.b2;

    int64_t nan_ticks = 0, refused = 0, clamped = 0;
    int64_t windows = 0, certified = 0, violations = 0, exits_uncertified = 0;
    int64_t acc_exits = 0;
    double max_s_over_band_cert = 0.0, max_meter_delta = 0.0, max_meter_extent = 0.0;
    int32_t prev_lag = law.tick.lag;
    float prev_abs_s = 0.0f;
    int mem_n = 0, rss_n = 0, mem_fail = 0;
    double acc_max_ratio = 0.0;
    int64_t first_lag_n_k = -1;

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int64_t k = 0; k < steps; ++k) {
        const int32_t ph = (int32_t)(k % SOAK_N);
        const float r = g_ref[ph];
        const float rn = g_ref[(ph + 1 == SOAK_N) ? 0 : ph + 1];
        const double y_true = plant.ops->measure_mm(plant.self);
        const double noise = SOAK_NOISE_COUNTS * (rng_uniform() + rng_uniform() - 1.0);
        const double counts = floor(y_true / SOAK_RES_MM + noise + 0.5);
        const float y = (float)(counts * SOAK_RES_MM);
        float u_req = 0.0f;
        if (smrc_arx_compute(&law, y, r, rn, &u_req) != SERVO_OK) {
            refused++;
            u_req = 0.0f;
        }
        const float u = fmath_clamp(u_req, -rt.cmd_limit_v, rt.cmd_limit_v);
        clamped += (u != u_req) ? 1 : 0;
        smrc_arx_record(&law, y, r, u);
        const float s = law.tick.s;
        const int32_t lag = law.tick.lag;
        if (lag > 1 && first_lag_n_k < 0) {
            first_lag_n_k = k;
        }
        if (lag != prev_lag) {
            band_monitor_reset(&bm);
            dist_meter_restart(&meter);
            acc_exits = 0;
            acc_max_ratio = 0.0;
        }
        prev_lag = lag;
        const float band = (lag > 1) ? rt.band_trk_mm : rt.band_smc_mm;
        (void)band_monitor_update(&bm, fabsf(s), band);
        /* The tick's exit from the band, governed by d[k-1] = the d measured now. */
        const int32_t dlag = law.tick.d_meas_lag;
        const float dband = (dlag > 1) ? rt.band_trk_mm : rt.band_smc_mm;
        const int exit_now = (dlag != 0 && prev_abs_s <= dband && fabsf(s) > dband) ? 1 : 0;
        const double ratio = (prev_abs_s <= dband) ? (double)fabsf(s) / (double)dband : 0.0;
        const int32_t pub = dist_meter_update(&meter, law.tick.d_meas, dlag);
        if (pub != 0) {
            acc_exits += exit_now;
            acc_max_ratio = (ratio > acc_max_ratio) ? ratio : acc_max_ratio;
            windows++;
            const double extent = fabs((double)meter.mid_mm - (double)dstar) + (double)meter.delta_mm;
            max_meter_delta = ((double)meter.delta_mm > max_meter_delta) ? (double)meter.delta_mm
                                                                           : max_meter_delta;
            max_meter_extent = (extent > max_meter_extent) ? extent : max_meter_extent;
            if (meter.result_valid == meter.window && extent <= (double)big_delta) {
                certified++;
                violations += acc_exits;
                max_s_over_band_cert =
                    (acc_max_ratio > max_s_over_band_cert) ? acc_max_ratio : max_s_over_band_cert;
            } else {
                exits_uncertified += acc_exits;
            }
            acc_exits = 0;
            acc_max_ratio = 0.0;
        } else if (meter.k == 1) {
            acc_exits = exit_now; /* a window began with this sample */
            acc_max_ratio = ratio;
        } else {
            acc_exits += exit_now;
            acc_max_ratio = (ratio > acc_max_ratio) ? ratio : acc_max_ratio;
        }
        prev_abs_s = fabsf(s);

        const double w = w_periodic(k) + w_aperiodic(k);
        plant.ops->step(plant.self, (double)u, w);
        if (!fmath_is_finite(u) || !fmath_is_finite(s) || !isfinite(pm.y) || !isfinite(pm.y_prev)) {
            nan_ticks++;
        }

        if ((k + 1) % sample_every == 0 && mem_n < SOAK_MEM_SAMPLES_MAX) {
            /* Delay d (1 = the latest) holds tick k + 1 - d. */
            double su = 0.0, su2 = 0.0, sd = 0.0, sd2 = 0.0, dmax = 0.0;
            int32_t cnt = 0;
            for (int32_t d = 1; d <= SOAK_N; ++d) {
                const float *smp = delay_line_at(&law.hist, d);
                if (smp == NULL) {
                    break;
                }
                const int64_t kt = k + 1 - d;
                const double uu = (double)smp[1];
                if (!isfinite(uu)) {
                    mem_fail = 1;
                }
                const double expect = g_up[kt % SOAK_N] - w_aperiodic(kt) / b_sum;
                const double dev = uu - expect;
                su += uu;
                su2 += uu * uu;
                sd += dev;
                sd2 += dev * dev;
                dmax = (fabs(dev) > dmax) ? fabs(dev) : dmax;
                cnt++;
            }
            mem_sample_t *m = &g_mem[mem_n++];
            m->k = k + 1;
            m->mean_u = (cnt > 0) ? su / cnt : 0.0;
            m->rms_u = (cnt > 0) ? sqrt(su2 / cnt) : 0.0;
            m->dev_mean = (cnt > 0) ? sd / cnt : 0.0;
            m->dev_rms = (cnt > 0) ? sqrt(sd2 / cnt) : 0.0;
            m->dev_max = dmax;
            if (cnt != SOAK_N || !(m->dev_rms <= RING_DEV_RMS_MAX) ||
                !(fabs(m->dev_mean) <= RING_DEV_MEAN_MAX)) {
                mem_fail = 1;
            }
        }
        if ((k + 1) % rss_every == 0 && rss_n < SOAK_RSS_SAMPLES_MAX) {
            g_rss_k[rss_n] = k + 1;
            g_rss[rss_n++] = rss_kb();
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    const double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);

    int rss_fail = 0;
    for (int i = 2; i < rss_n; ++i) {
        if (g_rss[i] != g_rss[1]) {
            rss_fail = 1;
        }
    }
    /* Trend of the memory: least-squares slope of dev_rms and of mean_u per 10^7 ticks. */
    double slope_dev = 0.0, slope_mean = 0.0;
    if (mem_n >= 3) {
        double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0;
        for (int i = 0; i < mem_n; ++i) {
            const double x = (double)g_mem[i].k / 1e7;
            sx += x;
            sy += g_mem[i].dev_rms;
            sz += g_mem[i].mean_u;
            sxx += x * x;
            sxy += x * g_mem[i].dev_rms;
            sxz += x * g_mem[i].mean_u;
        }
        const double den = mem_n * sxx - sx * sx;
        slope_dev = (mem_n * sxy - sx * sy) / den;
        slope_mean = (mem_n * sxz - sx * sz) / den;
    }
    double dev_rms_max = 0.0, dev_mean_max = 0.0, dev_rms_min = 1e300, mean_u_lo = 1e300,
           mean_u_hi = -1e300;
    for (int i = 0; i < mem_n; ++i) {
        dev_rms_max = (g_mem[i].dev_rms > dev_rms_max) ? g_mem[i].dev_rms : dev_rms_max;
        dev_rms_min = (g_mem[i].dev_rms < dev_rms_min) ? g_mem[i].dev_rms : dev_rms_min;
        dev_mean_max = (fabs(g_mem[i].dev_mean) > dev_mean_max) ? fabs(g_mem[i].dev_mean) : dev_mean_max;
        mean_u_lo = (g_mem[i].mean_u < mean_u_lo) ? g_mem[i].mean_u : mean_u_lo;
        mean_u_hi = (g_mem[i].mean_u > mean_u_hi) ? g_mem[i].mean_u : mean_u_hi;
    }

    printf("soak: %" PRId64 " steps of tracking (N = %d, 20 mm at 0.25 Hz, 100 Hz) on the paper plant, "
           "seed %" PRIu64 "\n", steps, SOAK_N, seed);
    printf("  law: rho %.4g eps %.4g delta %.4g c1 %.4g, Delta %.4g: band (Delta_QSM) %.6f mm "
           "(SMC %.6f), meter window %d, lag N from tick %" PRId64 "\n",
           (double)rt.trk.gains.law.rho, (double)rt.trk.gains.law.eps,
           (double)rt.trk.gains.law.delta, (double)rt.trk.c1, (double)big_delta,
           (double)rt.band_trk_mm, (double)rt.band_smc_mm, (int)rt.meter_window, first_lag_n_k);
    printf("  speed: %.3f s wall, %.3g steps/s\n", wall, (double)steps / wall);
    printf("  finite: %" PRId64 " non-finite ticks, %" PRId64 " refused computes, %" PRId64
           " clamped ticks\n", nan_ticks, refused, clamped);
    printf("  band: %" PRId64 " meter windows, %" PRId64 " certified inside Delta; %" PRId64
           " band violations in certified windows (max |s|/band %.4f), %" PRId64
           " band exits in uncertified windows; max measured Delta %.4f, max |mid - d*| + Delta "
           "%.4f; band monitor events %" PRIu32 "\n",
           windows, certified, violations, max_s_over_band_cert, exits_uncertified, max_meter_delta,
           max_meter_extent, bm.events);
    printf("  memory (stored u over the last period vs the plant inverse, every %" PRId64
           " steps): %d samples, dev RMS %.4f..%.4f V (bound %.2f), |dev mean| <= %.4f V (bound "
           "%.2f), mean u %.4f..%.4f V; trend per 1e7 steps: dev RMS %+.2e V, mean u %+.2e V\n",
           sample_every, mem_n, (mem_n > 0) ? dev_rms_min : 0.0, dev_rms_max, RING_DEV_RMS_MAX,
           dev_mean_max, RING_DEV_MEAN_MAX, (mem_n > 0) ? mean_u_lo : 0.0,
           (mem_n > 0) ? mean_u_hi : 0.0, slope_dev, slope_mean);
    for (int i = 0; i < mem_n; ++i) {
        if (mem_n <= 20 || i % (mem_n / 20) == 0 || i == mem_n - 1) {
            printf("    k %11" PRId64 ": mean u %+.5f  rms u %.5f  dev mean %+.5f  dev rms %.5f  "
                   "dev max %.4f\n", g_mem[i].k, g_mem[i].mean_u, g_mem[i].rms_u, g_mem[i].dev_mean,
                   g_mem[i].dev_rms, g_mem[i].dev_max);
        }
    }
    printf("  rss (VmRSS, kB, every %" PRId64 " steps):", rss_every);
    for (int i = 0; i < rss_n; ++i) {
        printf(" %ld", g_rss[i]);
    }
    printf("%s\n", (rss_n < 3) ? " (too few samples to judge)"
                               : (rss_fail ? " CHANGED after warm-up" : " (constant after warm-up)"));
    const int fail = (nan_ticks != 0 || refused != 0 || violations != 0 || mem_fail != 0 ||
                      mem_n == 0 || (check_rss && rss_fail));
    printf("{\"steps\": %" PRId64 ", \"steps_per_s\": %.4g, \"non_finite\": %" PRId64
           ", \"refused\": %" PRId64 ", \"windows\": %" PRId64 ", \"certified\": %" PRId64
           ", \"band_violations\": %" PRId64 ", \"ring_dev_rms_max\": %.5f, \"ring_dev_mean_max\": "
           "%.5f, \"ring_dev_rms_slope_per_1e7\": %.3e, \"rss_kb_last\": %ld, \"rss_constant\": %s, "
           "\"pass\": %s}\n",
           steps, (double)steps / wall, nan_ticks, refused, windows, certified, violations,
           dev_rms_max, dev_mean_max, slope_dev, (rss_n > 0) ? g_rss[rss_n - 1] : -1L,
           rss_fail ? "false" : "true", fail ? "false" : "true");
    if (fail) {
        printf("soak: FAILED%s%s%s%s\n", (nan_ticks || refused) ? " (non-finite)" : "",
               violations ? " (band violations)" : "", mem_fail ? " (memory bound)" : "",
               (check_rss && rss_fail) ? " (RSS changed)" : "");
        return 1;
    }
    printf("soak: passed\n");
    return 0;
}
