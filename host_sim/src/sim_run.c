/* SPDX-License-Identifier: MIT */
#include "sim/sim_run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"
#include "servo/smrc_arx.h"
#include "sim/disturbance.h"
#include "sim/plants.h"

/* Host history storage for the largest N the core supports. */
static float g_hist[SMRC_ARX_HIST_FLOATS(SERVO_N_MAX)];

sim_model_t sim_model_paper(void)
{
    const sim_model_t m = {PLANT_PAPER_A1, PLANT_PAPER_A2, PLANT_PAPER_B1, PLANT_PAPER_B2};
    return m;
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
    cfg->periods = 8;
    cfg->ref.kind = REF_SINE;
    cfg->ref.amp_mm = 20.0;
    cfg->ref.freq_hz = 0.25;
    cfg->dist_spec = "paper";
    cfg->u_max = 1e6;
    cfg->model = sim_model_paper();
}

static const char *const k_law_names[SIM_LAW_COUNT] = {"smrc", "smc"};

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
    lc.a1 = (float)cfg->model.a1;
    lc.a2 = (float)cfg->model.a2;
    lc.b1 = (float)cfg->model.b1;
    lc.b2 = (float)cfg->model.b2;
    lc.c1 = (float)cfg->c1;
    lc.c2 = (float)cfg->c2;
    lc.gains.law.rho = (float)cfg->rho;
    lc.gains.law.eps = (float)cfg->eps;
    lc.gains.law.delta = (float)cfg->delta;
    lc.gains.dstar = (float)cfg->dstar;
    lc.gains.period_n = (cfg->law == SIM_LAW_SMRC) ? cfg->n_period : 1;
    smrc_arx_t law;
    const servo_err_t le = smrc_arx_init(&law, &lc, g_hist, (int32_t)(sizeof g_hist / sizeof g_hist[0]));
    if (le != SERVO_OK) {
        snprintf(err, err_len, "law parameters refused: %s", servo_err_name(le));
        return -1;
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
    r.max_abs_s = calloc((size_t)windows, sizeof(double));
    r.max_abs_e_mm = calloc((size_t)windows, sizeof(double));
    r.rms_e_mm = calloc((size_t)windows, sizeof(double));
    if (r.max_abs_s == NULL || r.max_abs_e_mm == NULL || r.rms_e_mm == NULL) {
        sim_run_free(&r);
        dist_free(&dist);
        snprintf(err, err_len, "out of memory for %ld windows", (long)windows);
        return -1;
    }
    const double ts = plant.ts_s;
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
        const servo_err_t ce = smrc_arx_compute(&law, (float)y, (float)rk, (float)rn, &u_req);
        if (ce != SERVO_OK) {
            snprintf(err, err_len, "law refused at k=%ld: %s (plant diverged?)", (long)k,
                     servo_err_name(ce));
            sim_run_free(&r);
            dist_free(&dist);
            return -1;
        }
        const float u = fmath_clamp(u_req, (float)-cfg->u_max, (float)cfg->u_max);
        smrc_arx_record(&law, (float)y, (float)rk, u);
        if (law.lag == cfg->n_period && cfg->n_period > 1 && r.first_smrc_k < 0 &&
            cfg->law == SIM_LAW_SMRC) {
            r.first_smrc_k = k;
        }
        const double w = dist_at(&dist, k);
        const double e = plant.ops->position_mm(plant.self) - rk;
        const int32_t win = k / n;
        const double as = fabs((double)law.s);
        r.max_abs_s[win] = (as > r.max_abs_s[win]) ? as : r.max_abs_s[win];
        r.max_abs_e_mm[win] = (fabs(e) > r.max_abs_e_mm[win]) ? fabs(e) : r.max_abs_e_mm[win];
        sum_e2 += e * e;
        if ((k + 1) % n == 0) {
            r.rms_e_mm[win] = sqrt(sum_e2 / (double)n);
            sum_e2 = 0.0;
        }
        r.max_abs_u = (fabs((double)u) > r.max_abs_u) ? fabs((double)u) : r.max_abs_u;
        if (csv != NULL) {
            fprintf(csv, "%ld,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%ld,%.9g\n", (long)k, (double)k * ts,
                    rk, y, e, (double)law.s, (double)u, (long)law.lag, w);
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
}
