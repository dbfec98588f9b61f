/* SPDX-License-Identifier: MIT */
#include "sim/sim_run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"
#include "servo/pid.h"
#include "servo/smrc_arx.h"
#include "servo/smrc_pp.h"
#include "servo/smrc_pp_design.h"
#include "sim/disturbance.h"
#include "sim/pid_tune.h"
#include "sim/plants.h"

/* Host history storage for the largest N the core supports. */
static float g_hist[SMRC_ARX_HIST_FLOATS(SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX)];

sim_model_t sim_model_paper(void)
{
    const sim_model_t m = {2, 2, {PLANT_PAPER_A1, PLANT_PAPER_A2, 0.0, 0.0},
                           {PLANT_PAPER_B1, PLANT_PAPER_B2, 0.0, 0.0}};
    return m;
}

void sim_model_to_pp(const sim_model_t *m, smrc_pp_model_t *out)
{
    memset(out, 0, sizeof *out);
    out->na = m->na;
    out->nb = m->nb;
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX && i < SIM_ARX_ORDER_MAX; ++i) {
        out->a[i] = (float)m->a[i];
        out->b[i] = (float)m->b[i];
    }
}

void sim_run_defaults(sim_run_cfg_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->name = "custom";
    cfg->plant = "paper";
    cfg->law = SIM_LAW_SMRC;
    cfg->rho = 0.4;
    cfg->eps = 0.18;
    cfg->delta = 0.1;
    cfg->dstar = 0.0;
    cfg->big_delta = 0.2;
    cfg->c1 = -0.5;
    cfg->c2 = 1.0;
    cfg->n_period = 400;
    cfg->interp = SMRC_INTERP_CUBIC; /* a fractional period: measured better than linear (README) */
    cfg->periods = 8;
    cfg->ref.kind = REF_SINE;
    cfg->ref.amp_mm = 20.0;
    cfg->ref.freq_hz = 0.25;
    cfg->dist_spec = "paper";
    cfg->u_max = 1e6;
    cfg->model = sim_model_paper();
    cfg->pid = sim_pid_pmslm();
    cfg->cancel_radius = -1.0;
}

static const char *const k_law_names[SIM_LAW_COUNT] = {"smrc", "smc", "pid"};

sim_pid_t sim_pid_pmslm(void)
{
    /* Tuned on the pmslm axis in velocity mode: loop gain Kp (b1 + b2) / (1 - a2) = 0.81 per
     * sample, as aggressive as the SMC's rho = 0.8 (a sweep of Kp 0.6..1.5, Ki 0.01..0.2 gave
     * the smallest error at the largest Kp and the smallest Ki); integral zero at
     * 0.02 / Ts = 2 rad/s; no D: the amplifier's velocity loop supplies the damping. */
    const sim_pid_t p = {1.3, 0.02, 0.0, 0.002, 1};
    return p;
}

int sim_controller_apply(const char *name, sim_run_cfg_t *cfg)
{
    const int exp_law = (strcmp(name, "smc-exp") == 0 || strcmp(name, "smrc-exp") == 0);
    char base[8];
    if (exp_law) {
        const size_t n = strlen(name) - 4; /* drop "-exp" */
        memcpy(base, name, n);
        base[n] = '\0';
    } else if (strlen(name) < sizeof base) {
        strcpy(base, name);
    } else {
        return -1;
    }
    sim_law_t law;
    if (sim_law_parse(base, &law) != 0) {
        return -1;
    }
    cfg->law = law;
    if (exp_law) {
        cfg->delta = 0.0;
    }
    return 0;
}

double sim_acf(const double *e, int32_t count, int32_t from, int32_t lag)
{
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (int32_t k = (from > 0 ? from : 0) + lag; k < count; ++k) {
        sxy += e[k] * e[k - lag];
        sxx += e[k] * e[k];
        syy += e[k - lag] * e[k - lag];
    }
    return (sxx > 0.0 && syy > 0.0) ? sxy / sqrt(sxx * syy) : 0.0;
}

sim_steady_t sim_steady(const sim_run_result_t *r, int32_t n_period, int32_t from_window)
{
    sim_steady_t st;
    memset(&st, 0, sizeof st);
    const int32_t from = from_window * n_period;
    double s2 = 0.0;
    int32_t cnt = 0;
    for (int32_t k = (from > 0 ? from : 0); k < r->samples; ++k) {
        const double a = fabs(r->e_mm[k]);
        st.max_abs_e_mm = (a > st.max_abs_e_mm) ? a : st.max_abs_e_mm;
        s2 += r->e_mm[k] * r->e_mm[k];
        cnt++;
    }
    st.rms_e_mm = (cnt > 0) ? sqrt(s2 / (double)cnt) : 0.0;
    /* The lag-N correlation over the steady part (its first period is the lag's history). */
    st.acf_lag_n = sim_acf(r->e_mm, r->samples, from, n_period);
    st.max_abs_u = r->max_abs_u;
    return st;
}

const char *sim_law_name(sim_law_t law)
{
    return ((int)law >= 0 && law < SIM_LAW_COUNT) ? k_law_names[law] : "?";
}

int sim_law_parse(const char *name, sim_law_t *law)
{
    for (int i = 0; i < (int)SIM_LAW_COUNT; ++i) {
        if (strcmp(name, k_law_names[i]) == 0) {
            *law = (sim_law_t)i;
            return 0;
        }
    }
    return -1;
}

double sim_max_from(const double *a, int32_t count, int32_t from)
{
    double m = 0.0;
    for (int32_t i = (from > 0 ? from : 0); i < count; ++i) {
        m = (a[i] > m) ? a[i] : m;
    }
    return m;
}

int sim_run(const sim_run_cfg_t *cfg, FILE *csv, sim_run_result_t *res, char *err,
            size_t err_len)
{
    plant_t plant;
    if (sim_plant_open(cfg->plant, &plant) != 0) {
        snprintf(err, err_len, "--plant: '%s' is not one of %s", cfg->plant, sim_plant_names());
        return -1;
    }
    if (cfg->n_period < 1 || cfg->n_period > SERVO_N_MAX) {
        snprintf(err, err_len, "--N: %ld is outside 1..%d", (long)cfg->n_period, SERVO_N_MAX);
        return -1;
    }
    if (cfg->periods < 1 || cfg->periods > 100000) {
        snprintf(err, err_len, "--periods: %ld is outside 1..100000", (long)cfg->periods);
        return -1;
    }
    smrc_arx_config_t lc;
    lc.a1 = (float)cfg->model.a[0];
    lc.a2 = (float)cfg->model.a[1];
    lc.b1 = (float)cfg->model.b[0];
    lc.b2 = (float)cfg->model.b[1];
    lc.c1 = (float)cfg->c1;
    lc.c2 = (float)cfg->c2;
    lc.gains.law.rho = (float)cfg->rho;
    lc.gains.law.eps = (float)cfg->eps;
    lc.gains.law.delta = (float)cfg->delta;
    lc.gains.dstar = (float)cfg->dstar;
    lc.gains.period_n = (cfg->law == SIM_LAW_SMRC) ? cfg->n_period : 1;
    /* The period read (Q filter, fractional period) belongs to the SMRC; the SMC has no memory. */
    lc.gains.period_frac = (cfg->law == SIM_LAW_SMRC) ? (float)cfg->n_frac : 0.0f;
    lc.gains.q_filter = (cfg->law == SIM_LAW_SMRC) ? cfg->q_filter : (int32_t)SMRC_Q_OFF;
    lc.gains.interp = cfg->interp;
    const double ts = plant.ts_s;
    if (cfg->model_ts_s > 0.0 && fabs(cfg->model_ts_s - ts) > 1e-9 * ts) {
        snprintf(err, err_len, "--model: identified at ts_s = %g s, but the plant runs at %g s",
                 cfg->model_ts_s, ts);
        return -1;
    }
    /* The design step on the run's model: which form, and smrc_pp's surfaces and Q filter. */
    smrc_pp_model_t pm;
    sim_model_to_pp(&cfg->model, &pm);
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    spec.pole_hz = (float)cfg->pole_hz;
    if (cfg->cancel_radius >= 0.0) {
        spec.cancel_radius = (float)cfg->cancel_radius;
    }
    if (cfg->q_filter != (int32_t)SMRC_Q_OFF) {
        spec.q_filter = cfg->q_filter;
    }
    smrc_pp_design_t dsg;
    const servo_err_t de = smrc_pp_design(&pm, (float)ts, &spec, &dsg);
    const int arx22 = (cfg->model.na == 2 && cfg->model.nb == 2);
    int use_pp = 0;
    if (cfg->form == SIM_FORM_PP || (cfg->form == SIM_FORM_AUTO && (!arx22 || (de == SERVO_OK && dsg.use_arx == 0)))) {
        use_pp = 1;
    }
    if (cfg->law == SIM_LAW_PID && de != SERVO_OK) {
        use_pp = 0; /* the baseline runs; the sliding law only keeps its trace where it can */
    }
    if (use_pp && de != SERVO_OK) {
        snprintf(err, err_len, "design step refused the model: %s", servo_err_name(de));
        return -1;
    }
    if (!use_pp && !arx22 && cfg->law != SIM_LAW_PID) {
        snprintf(err, err_len, "law (18) needs an ARX(2,2) model (this one is ARX(%ld,%ld))",
                 (long)cfg->model.na, (long)cfg->model.nb);
        return -1;
    }
    smrc_arx_t law;
    smrc_pp_t ppl;
    smrc_pp_config_t ppc;
    memset(&ppc, 0, sizeof ppc);
    const int32_t hist_floats = (int32_t)(sizeof g_hist / sizeof g_hist[0]);
    servo_err_t le = SERVO_OK;
    if (use_pp) {
        /* the design's (or the checked given) Q filter on the period memory */
        smrc_pp_config_make(&pm, &dsg, &lc.gains, &ppc);
        le = smrc_pp_init(&ppl, &ppc, g_hist, hist_floats);
    } else {
        le = smrc_arx_init(&law, &lc, g_hist, hist_floats);
    }
    if (le != SERVO_OK) {
        snprintf(err, err_len, "law parameters refused: %s", servo_err_name(le));
        return -1;
    }
    /* The baseline: series PID; feed-forward = the model's inverse for a velocity ramp. */
    pid_state_t pid;
    const double kv = (1.0 - cfg->model.a[1]) / (cfg->model.b[0] + cfg->model.b[1]);
    const double tau = cfg->pid.d_tau_s;
    pid_config_t pc;
    pc.kp = (float)cfg->pid.kp;
    pc.ki = (float)cfg->pid.ki;
    pc.kd = (float)cfg->pid.kd;
    pc.kr = 1.0f;
    pc.c1 = (float)(2.0 * ts / (ts + 2.0 * tau));
    pc.c2 = (float)((ts - 2.0 * tau) / (ts + 2.0 * tau));
    pc.u_min = (float)-cfg->u_max;
    pc.u_max = (float)cfg->u_max;
    pc.kff_v = cfg->pid.feed_forward ? (float)kv : 0.0f;
    pc.kff_a = cfg->pid.feed_forward
                   ? (float)((cfg->model.a[1] + cfg->model.b[1] * kv) / (cfg->model.b[0] + cfg->model.b[1]))
                   : 0.0f;
    if (cfg->law == SIM_LAW_PID && cfg->pid_tuned != 0) {
        /* The stated rule on the same model the sliding-mode law gets (pid_tune.h). */
        pid_tune_result_t pt;
        char terr[256];
        if (pid_tune(cfg->model.a, cfg->model.na, cfg->model.b, cfg->model.nb, ts, NULL, &pt, terr,
                     sizeof terr) != 0) {
            snprintf(err, err_len, "PID tuning refused the model: %s", terr);
            return -1;
        }
        pc.kp = (float)pt.kp;
        pc.ki = (float)pt.ki;
        pc.kd = (float)pt.kd;
        pc.c1 = (float)pt.c1;
        pc.c2 = (float)pt.c2;
        pc.kff_v = (float)pt.kff_v;
        pc.kff_a = (float)pt.kff_a;
    }
    if (cfg->law == SIM_LAW_PID) {
        const servo_err_t pe = pid_init(&pid, &pc);
        if (pe != SERVO_OK) {
            snprintf(err, err_len, "PID gains refused: %s", servo_err_name(pe));
            return -1;
        }
    }
    disturbance_t dist;
    if (dist_parse(cfg->dist_spec, cfg->n_period, &dist, err, err_len) != 0) {
        return -1;
    }
    const int32_t n = cfg->n_period;
    const int32_t windows = cfg->periods;
    sim_run_result_t r;
    memset(&r, 0, sizeof r);
    r.windows = windows;
    r.first_smrc_k = -1;
    r.form_used = use_pp ? SIM_FORM_PP : SIM_FORM_18;
    r.pole_hz_used = use_pp ? (double)dsg.pole_hz : 0.0;
    r.q_used = use_pp ? ppc.gains.q_filter : lc.gains.q_filter;
    r.max_abs_s = calloc((size_t)windows, sizeof(double));
    r.max_abs_e_mm = calloc((size_t)windows, sizeof(double));
    r.rms_e_mm = calloc((size_t)windows, sizeof(double));
    const size_t total_sz = (size_t)n * (size_t)windows;
    r.e_mm = calloc(total_sz, sizeof(double));
    r.y_mm = calloc(total_sz, sizeof(double));
    r.u = calloc(total_sz, sizeof(double));
    if (r.max_abs_s == NULL || r.max_abs_e_mm == NULL || r.rms_e_mm == NULL || r.e_mm == NULL ||
        r.y_mm == NULL || r.u == NULL) {
        sim_run_free(&r);
        dist_free(&dist);
        snprintf(err, err_len, "out of memory for %ld windows", (long)windows);
        return -1;
    }
    plant.ops->reset(plant.self, ref_at(&cfg->ref, 0, ts) + cfg->y0_offset_mm);
    if (csv != NULL) {
        fprintf(csv, "k,t_s,r_mm,y_mm,e_mm,s,u,lag,w\n");
    }
    const int32_t total = n * windows;
    double sum_e2 = 0.0;
    for (int32_t k = 0; k < total; ++k) {
        const double y = plant.ops->measure_mm(plant.self);
        const double rk = ref_at(&cfg->ref, k, ts);
        const double rn = ref_at(&cfg->ref, k + 1, ts);
        float u_req = 0.0f;
        const servo_err_t ce = use_pp ? smrc_pp_compute(&ppl, (float)y, (float)rk, (float)rn, &u_req)
                                      : smrc_arx_compute(&law, (float)y, (float)rk, (float)rn, &u_req);
        servo_err_t pe = SERVO_OK;
        if (cfg->law == SIM_LAW_PID) {
            /* s and the law's history are still kept, for the trace and a later switch. */
            pe = pid_step(&pid, (float)rk, (float)rn, (float)y, &u_req);
        }
        if (ce != SERVO_OK || pe != SERVO_OK) {
            snprintf(err, err_len, "law refused at k=%ld: %s (plant diverged?)", (long)k,
                     servo_err_name(ce != SERVO_OK ? ce : pe));
            sim_run_free(&r);
            dist_free(&dist);
            return -1;
        }
        const float u = fmath_clamp(u_req, (float)-cfg->u_max, (float)cfg->u_max);
        if (use_pp) {
            smrc_pp_record(&ppl, (float)y, (float)rk, u);
        } else {
            smrc_arx_record(&law, (float)y, (float)rk, u);
        }
        const smrc_tick_t *tick = use_pp ? &ppl.tick : &law.tick;
        if (tick->lag == cfg->n_period && cfg->n_period > 1 && r.first_smrc_k < 0 &&
            cfg->law == SIM_LAW_SMRC) {
            r.first_smrc_k = k;
        }
        const double w = dist_at(&dist, k);
        const double e = plant.ops->position_mm(plant.self) - rk;
        const int32_t win = k / n;
        const double as = fabs((double)tick->s);
        r.max_abs_s[win] = (as > r.max_abs_s[win]) ? as : r.max_abs_s[win];
        r.max_abs_e_mm[win] = (fabs(e) > r.max_abs_e_mm[win]) ? fabs(e) : r.max_abs_e_mm[win];
        sum_e2 += e * e;
        if ((k + 1) % n == 0) {
            r.rms_e_mm[win] = sqrt(sum_e2 / (double)n);
            sum_e2 = 0.0;
        }
        r.max_abs_u = (fabs((double)u) > r.max_abs_u) ? fabs((double)u) : r.max_abs_u;
        r.e_mm[k] = e;
        r.y_mm[k] = y;
        r.u[k] = (double)u;
        if (csv != NULL) {
            fprintf(csv, "%ld,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%ld,%.9g\n", (long)k, (double)k * ts,
                    rk, y, e, (double)tick->s, (double)u, (long)tick->lag, w);
        }
        plant.ops->step(plant.self, (double)u, w);
    }
    r.samples = total;
    dist_free(&dist);
    *res = r;
    return 0;
}

void sim_run_free(sim_run_result_t *res)
{
    free(res->max_abs_s);
    free(res->max_abs_e_mm);
    free(res->rms_e_mm);
    res->max_abs_s = NULL;
    res->max_abs_e_mm = NULL;
    res->rms_e_mm = NULL;
    free(res->e_mm);
    free(res->y_mm);
    free(res->u);
    res->e_mm = NULL;
    res->y_mm = NULL;
    res->u = NULL;
}
