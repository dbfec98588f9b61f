/* SPDX-License-Identifier: MIT */
/* The PMSLM axis: mechanics, ELMO-style amplifier, 5 um encoder (see plant_pmslm.h). */
#include "sim/plant_pmslm.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"

void pmslm_params_default(pmslm_params_t *p)
{
    /* Mechanics: a short-stroke iron-core PMSLM on two ball-rail guides. */
    p->mass_kg = 2.0;                /* kg: forcer 0.9 + carriage and guides 1.1 */
    p->kf_n_per_a = 25.0;            /* N/A: small iron-core forcer */
    p->visc_n_s_per_m = 10.0;        /* N s/m: guide lubricant, magnet eddy currents */
    p->coulomb_n = 2.0;              /* N: two preloaded ball-rail carriages and cable chain */
    p->static_n = 2.6;               /* N: breakaway */
    p->stribeck_m_s = 2.0e-3;        /* m/s: 2 mm/s */
    p->v_reg_m_s = 5.0e-4;           /* m/s: 0.5 mm/s, sign regularisation (pre-sliding) */
    p->pole_pitch_m = 12.0e-3;       /* m: 12 mm pole pitch */
    p->cogging_n = 6.5;              /* N: slot cogging, period 2 tau_p / 3 = 8 mm (unskewed) */
    p->cogging_phase_turns = 0.1;    /* turns: magnet track not aligned with the scale zero */
    p->ripple_frac = 0.02;           /* 1: 2 % force ripple, period tau_p / 3 */
    /* Amplifier: ELMO-style, velocity mode, +-10 V. */
    p->mode = PMSLM_AMP_VELOCITY;
    p->cmd_max_v = 10.0;             /* V */
    p->vel_scale_m_s_per_v = 0.0624; /* (m/s)/V: 62.4 mm/s per volt */
    p->cur_scale_a_per_v = 1.0;      /* A/V: current mode */
    p->vel_kp_a_s_per_m = 60.0;      /* A/(m/s): Kf Kp / m = 750 1/s, 120 Hz velocity loop */
    p->vel_ki_a_per_m_s = 5500.0;    /* A/m: PI zero at 92 1/s, the loop's slight overshoot */
    p->cur_tau_s = 2.0e-4;           /* s: 0.8 kHz current loop bandwidth */
    p->i_max_a = 8.0;                /* A peak: 200 N */
    p->latency_s = 1.0e-3;           /* s: ISR compute + DAC update */
    /* Encoder: RENISHAW-style 5 um scale, clean by default. */
    p->enc_res_m = 5.0e-6;           /* m */
    p->enc_noise_counts = 0.0;       /* counts RMS */
    p->enc_glitch_prob = 0.0;        /* per read */
    p->enc_glitch_counts = 20.0;     /* counts */
    p->seed = 0x5eed5eedULL;
    /* Integration */
    p->ts_s = 0.01;                  /* s: the paper's control period */
    p->substeps = 100;               /* 100 us sub-step (10 kHz, the amplifier's loop rate) */
}

const char *pmslm_params_check(const pmslm_params_t *p)
{
    const double pos[] = {p->mass_kg, p->kf_n_per_a, p->stribeck_m_s, p->v_reg_m_s,
                          p->pole_pitch_m, p->cmd_max_v, p->vel_scale_m_s_per_v,
                          p->cur_scale_a_per_v, p->cur_tau_s, p->i_max_a, p->enc_res_m,
                          p->ts_s};
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; ++i) {
        if (!(pos[i] > 0.0) || !isfinite(pos[i])) {
            return "a constant that must be positive is not";
        }
    }
    const double nonneg[] = {p->visc_n_s_per_m, p->coulomb_n, p->cogging_n, p->ripple_frac,
                             p->vel_kp_a_s_per_m, p->vel_ki_a_per_m_s, p->latency_s,
                             p->enc_noise_counts, p->enc_glitch_prob, p->enc_glitch_counts};
    for (size_t i = 0; i < sizeof nonneg / sizeof nonneg[0]; ++i) {
        if (!(nonneg[i] >= 0.0) || !isfinite(nonneg[i])) {
            return "a constant that must be >= 0 is not";
        }
    }
    if (!(p->static_n >= p->coulomb_n)) {
        return "static friction below Coulomb friction";
    }
    if (!(p->latency_s < p->ts_s)) {
        return "latency must be shorter than the control period";
    }
    if (p->substeps < 1 || p->substeps > 100000) {
        return "substeps outside 1..100000";
    }
    if (p->mode != PMSLM_AMP_VELOCITY && p->mode != PMSLM_AMP_CURRENT) {
        return "unknown amplifier mode";
    }
    return "";
}

/* The constants a user may set by name (--axis NAME=VALUE), with their kind. */
typedef struct {
    const char *name;
    size_t offset;
    int kind; /* 0 double, 1 int32_t, 2 uint64_t */
} pmslm_field_t;

#define PMSLM_D(f) {#f, offsetof(pmslm_params_t, f), 0}
#define PMSLM_I(f) {#f, offsetof(pmslm_params_t, f), 1}
static const pmslm_field_t k_pmslm_fields[] = {
    PMSLM_D(mass_kg), PMSLM_D(kf_n_per_a), PMSLM_D(visc_n_s_per_m), PMSLM_D(coulomb_n),
    PMSLM_D(static_n), PMSLM_D(stribeck_m_s), PMSLM_D(v_reg_m_s), PMSLM_D(pole_pitch_m),
    PMSLM_D(cogging_n), PMSLM_D(cogging_phase_turns), PMSLM_D(ripple_frac), PMSLM_I(mode),
    PMSLM_D(cmd_max_v), PMSLM_D(vel_scale_m_s_per_v), PMSLM_D(cur_scale_a_per_v),
    PMSLM_D(vel_kp_a_s_per_m), PMSLM_D(vel_ki_a_per_m_s), PMSLM_D(cur_tau_s), PMSLM_D(i_max_a),
    PMSLM_D(latency_s), PMSLM_D(enc_res_m), PMSLM_D(enc_noise_counts), PMSLM_D(enc_glitch_prob),
    PMSLM_D(enc_glitch_counts), {"seed", offsetof(pmslm_params_t, seed), 2}, PMSLM_D(ts_s),
    PMSLM_I(substeps),
};
#define PMSLM_N_FIELDS (sizeof k_pmslm_fields / sizeof k_pmslm_fields[0])

int pmslm_params_set(pmslm_params_t *p, const char *assignment, char *err, size_t err_len)
{
    const char *eq = strchr(assignment, '=');
    if (eq == NULL || eq == assignment) {
        snprintf(err, err_len, "'%s' is not NAME=VALUE", assignment);
        return -1;
    }
    const size_t n = (size_t)(eq - assignment);
    const pmslm_field_t *f = NULL;
    for (size_t i = 0; i < PMSLM_N_FIELDS; ++i) {
        if (strlen(k_pmslm_fields[i].name) == n &&
            strncmp(k_pmslm_fields[i].name, assignment, n) == 0) {
            f = &k_pmslm_fields[i];
        }
    }
    if (f == NULL) {
        snprintf(err, err_len, "'%.*s' is not a constant of the pmslm axis (%s)", (int)n,
                 assignment, pmslm_params_names());
        return -1;
    }
    char *end = NULL;
    const double v = strtod(eq + 1, &end);
    if (end == eq + 1 || *end != '\0' || !isfinite(v)) {
        snprintf(err, err_len, "%s: '%s' is not a finite number", f->name, eq + 1);
        return -1;
    }
    pmslm_params_t q = *p;
    char *base = (char *)&q + f->offset;
    if (f->kind == 0) {
        *(double *)(void *)base = v;
    } else if (v != floor(v) || v < 0.0 || v > 2147483647.0) {
        snprintf(err, err_len, "%s: '%s' is not a whole number >= 0", f->name, eq + 1);
        return -1;
    } else if (f->kind == 1) {
        *(int32_t *)(void *)base = (int32_t)v;
    } else {
        *(uint64_t *)(void *)base = (uint64_t)v;
    }
    const char *why = pmslm_params_check(&q);
    if (why[0] != '\0') {
        snprintf(err, err_len, "%s=%s refused: %s", f->name, eq + 1, why);
        return -1;
    }
    *p = q;
    return 0;
}

const char *pmslm_params_names(void)
{
    static char names[1024];
    if (names[0] == '\0') {
        size_t used = 0;
        for (size_t i = 0; i < PMSLM_N_FIELDS && used + 40 < sizeof names; ++i) {
            used += (size_t)snprintf(names + used, sizeof names - used, "%s%s", i ? ", " : "",
                                     k_pmslm_fields[i].name);
        }
    }
    return names;
}

double pmslm_friction_n(const pmslm_params_t *p, double v_m_s)
{
    const double q = v_m_s / p->stribeck_m_s;
    const double level = p->coulomb_n + (p->static_n - p->coulomb_n) / (1.0 + q * q);
    const double sgn = v_m_s / sqrt(v_m_s * v_m_s + p->v_reg_m_s * p->v_reg_m_s);
    return level * sgn + p->visc_n_s_per_m * v_m_s;
}

double pmslm_cogging_n(const pmslm_params_t *p, double x_m)
{
    /* Slot pitch 2 tau_p / 3 (three slots per pole pair): the cogging fundamental. */
    const double turns = 1.5 * x_m / p->pole_pitch_m + p->cogging_phase_turns;
    const double wrapped = turns - (double)(int64_t)turns; /* keeps the float argument small */
    return p->cogging_n * (double)fmath_sin_turns((float)wrapped);
}

static double pmslm_clampd(double x, double lim)
{
    return (x > lim) ? lim : ((x < -lim) ? -lim : x);
}

/* Force ripple factor 1 + r sin(2 pi x / (tau_p / 3)). */
static double pmslm_ripple(const pmslm_params_t *p, double x_m)
{
    const double turns = 3.0 * x_m / p->pole_pitch_m;
    const double wrapped = turns - (double)(int64_t)turns;
    return 1.0 + p->ripple_frac * (double)fmath_sin_turns((float)wrapped);
}

/* State derivative. s = {x, v, i, z}; u_v the analog command (clamped), w_n the load force. */
static void pmslm_deriv(const plant_pmslm_t *m, const double s[4], double u_v, double w_n,
                        double ds[4])
{
    const pmslm_params_t *p = &m->p;
    double i_cmd = 0.0;
    double dz = 0.0;
    if (m->enabled) {
        if (p->mode == PMSLM_AMP_VELOCITY) {
            const double ev = p->vel_scale_m_s_per_v * u_v - s[1];
            const double raw = p->vel_kp_a_s_per_m * ev + p->vel_ki_a_per_m_s * s[3];
            i_cmd = pmslm_clampd(raw, p->i_max_a);
            /* Conditional integration: the integrator holds while the limit is pushed on. */
            const int pushing = (raw > p->i_max_a && ev > 0.0) || (raw < -p->i_max_a && ev < 0.0);
            dz = pushing ? 0.0 : ev;
        } else {
            const double raw = p->cur_scale_a_per_v * u_v;
            i_cmd = pmslm_clampd(raw, p->i_max_a);
        }
    }
    const double f_motor = m->enabled ? p->kf_n_per_a * s[2] * pmslm_ripple(p, s[0]) : 0.0;
    const double f = f_motor + pmslm_cogging_n(p, s[0]) - pmslm_friction_n(p, s[1]) + w_n;
    ds[0] = s[1];
    ds[1] = f / p->mass_kg;
    ds[2] = m->enabled ? (i_cmd - s[2]) / p->cur_tau_s : 0.0;
    ds[3] = dz;
}

static void pmslm_rk4(plant_pmslm_t *m, double u_v, double w_n, double h)
{
    double s0[4] = {m->x_m, m->v_m_s, m->i_a, m->z_m};
    double k1[4], k2[4], k3[4], k4[4], t[4];
    pmslm_deriv(m, s0, u_v, w_n, k1);
    for (int j = 0; j < 4; ++j) {
        t[j] = s0[j] + 0.5 * h * k1[j];
    }
    pmslm_deriv(m, t, u_v, w_n, k2);
    for (int j = 0; j < 4; ++j) {
        t[j] = s0[j] + 0.5 * h * k2[j];
    }
    pmslm_deriv(m, t, u_v, w_n, k3);
    for (int j = 0; j < 4; ++j) {
        t[j] = s0[j] + h * k3[j];
    }
    pmslm_deriv(m, t, u_v, w_n, k4);
    m->x_m = s0[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
    m->v_m_s = s0[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
    m->i_a = s0[2] + h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]);
    m->z_m = s0[3] + h / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]);
}

/* xorshift64*: small, seeded, the same sequence on every target. */
static uint64_t pmslm_rand_u64(plant_pmslm_t *m)
{
    uint64_t x = m->rng;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    m->rng = x;
    return x * 0x2545F4914F6CDD1DULL;
}

/* Uniform in [0, 1). */
static double pmslm_rand_unit(plant_pmslm_t *m)
{
    return (double)(pmslm_rand_u64(m) >> 11) * (1.0 / 9007199254740992.0);
}

/* Approximately standard normal: Irwin-Hall sum of 12 uniforms (no libm). */
static double pmslm_rand_normal(plant_pmslm_t *m)
{
    double s = 0.0;
    for (int i = 0; i < 12; ++i) {
        s += pmslm_rand_unit(m);
    }
    return s - 6.0;
}

/* Latch the encoder: nearest count (count edges at half counts), noise and glitches. */
static void pmslm_latch(plant_pmslm_t *m)
{
    const pmslm_params_t *p = &m->p;
    double q = m->x_m / p->enc_res_m;
    if (p->enc_noise_counts > 0.0) {
        q += p->enc_noise_counts * pmslm_rand_normal(m);
    }
    int64_t n = (int64_t)((q >= 0.0) ? q + 0.5 : q - 0.5);
    if (p->enc_glitch_prob > 0.0 && pmslm_rand_unit(m) < p->enc_glitch_prob) {
        const int64_t g = (int64_t)(p->enc_glitch_counts + 0.5);
        n += ((pmslm_rand_u64(m) >> 63) != 0U) ? g : -g;
    }
    m->y_count_m = (double)n * p->enc_res_m;
}

static void pmslm_reset(void *self, double y0_mm)
{
    plant_pmslm_t *m = self;
    m->x_m = y0_mm * 1e-3;
    m->v_m_s = 0.0;
    m->i_a = 0.0;
    m->z_m = 0.0;
    m->u_hold_v = 0.0;
    m->rng = (m->p.seed != 0U) ? m->p.seed : 0x9E3779B97F4A7C15ULL;
    pmslm_latch(m);
}

static double pmslm_measure(void *self)
{
    const plant_pmslm_t *m = self;
    return m->y_count_m * 1e3;
}

static double pmslm_position(const void *self)
{
    const plant_pmslm_t *m = self;
    return m->x_m * 1e3;
}

/* u: analog command (V); w: external load force (N). */
static void pmslm_step(void *self, double u, double w)
{
    plant_pmslm_t *m = self;
    const pmslm_params_t *p = &m->p;
    /* A NaN command reads as 0 V (the DAC cannot output it); then the +-10 V clamp. */
    const double u_v = (m->enabled && isfinite(u)) ? pmslm_clampd(u, p->cmd_max_v) : 0.0;
    const double h = p->ts_s / (double)p->substeps;
    const int32_t n_lat = (int32_t)(p->latency_s / h + 0.5);
    for (int32_t j = 0; j < p->substeps; ++j) {
        pmslm_rk4(m, (j < n_lat) ? m->u_hold_v : u_v, w, h);
    }
    m->u_hold_v = u_v;
    pmslm_latch(m);
}

static void pmslm_enable(void *self, bool on)
{
    plant_pmslm_t *m = self;
    if (!on) {
        /* The bridge is off: no current, and the velocity integrator is cleared. */
        m->i_a = 0.0;
        m->z_m = 0.0;
        m->u_hold_v = 0.0;
    }
    m->enabled = on ? 1 : 0;
}

const plant_ops_t plant_pmslm_ops = {
    .name = "pmslm",
    .reset = pmslm_reset,
    .measure_mm = pmslm_measure,
    .position_mm = pmslm_position,
    .step = pmslm_step,
    .set_enable = pmslm_enable,
};

int plant_pmslm_init(plant_t *plant, plant_pmslm_t *m, const pmslm_params_t *p)
{
    if (pmslm_params_check(p)[0] != '\0') {
        return -1;
    }
    m->p = *p;
    m->enabled = 1;
    pmslm_reset(m, 0.0);
    plant->ops = &plant_pmslm_ops;
    plant->self = m;
    plant->ts_s = p->ts_s;
    return 0;
}
