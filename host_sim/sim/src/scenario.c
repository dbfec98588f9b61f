/* SPDX-License-Identifier: MIT */
#include "sim/scenario.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define SCN_MAX 16

static sim_scenario_t g_scn[SCN_MAX];
static int g_count = -1;

static sim_scenario_t *scn_add(const char *name, const char *what)
{
    sim_scenario_t *s = &g_scn[g_count++];
    s->name = name;
    s->what = what;
    sim_run_defaults(&s->cfg);
    s->cfg.name = name;
    s->paper_al = NAN;
    s->paper_qsm = NAN;
    s->paper_mdr = NAN;
    return s;
}

/* Section 5.1: rho = 0.4, c = [-0.5, 1], r = 20 sin(2 pi 0.25 t), the paper's xi, Delta = 0.2. */
static void scn_case(const char *name, const char *what, double eps, double delta, double al,
                     double qsm, double mdr)
{
    sim_scenario_t *s = scn_add(name, what);
    s->cfg.eps = eps;
    s->cfg.delta = delta;
    s->paper_al = al;
    s->paper_qsm = qsm;
    s->paper_mdr = mdr;
}

/* Section 5.2's gains: rho = 0.8, c = -0.5, eps = 0.005, delta = 0.01. */
static sim_scenario_t *scn_experiment(const char *name, const char *what, sim_law_t law)
{
    sim_scenario_t *s = scn_add(name, what);
    s->cfg.law = law;
    s->cfg.rho = 0.8;
    s->cfg.eps = 0.005;
    s->cfg.delta = 0.01;
    return s;
}

static void scn_build(void)
{
    if (g_count >= 0) {
        return;
    }
    g_count = 0;
    scn_case("paper-case1", "section 5.1 case 1: eps < (1-rho) delta", 0.05, 0.1, 0.4, 0.4, 0.4);
    scn_case("paper-case2", "section 5.1 case 2: eps = (1-rho) delta", 0.10, 0.1, 0.3109, 0.3109,
             0.4708);
    scn_case("paper-case3", "section 5.1 case 3: eps = (1-rho)(delta+Delta), smallest AL", 0.18,
             0.1, 0.2, 0.2322, 0.5899);
    scn_case("paper-case4", "section 5.1 case 4: eps > (1-rho)(delta+Delta)", 0.20, 0.1, 0.2096,
             0.2409, 0.6204);
    scn_case("paper-case5", "section 5.1 case 5: large eps and delta", 0.85, 0.5, 0.3401, 0.3401,
             1.3715);

    sim_scenario_t *p = scn_experiment("paper-positioning",
                                       "section 5.2 positioning: S-curve 0 -> 40 mm, SMC (16)",
                                       SIM_LAW_SMC);
    p->cfg.ref.kind = REF_SCURVE;
    p->cfg.ref.dist_mm = 40.0;
    p->cfg.ref.t0_s = 1.0;
    p->cfg.ref.tmove_s = 2.0;
    p->cfg.n_period = 100; /* 1 s statistics windows */
    p->cfg.periods = 6;

    sim_scenario_t *t = scn_experiment("paper-tracking-smc",
                                       "section 5.2 tracking: r = 50 sin(2 pi 0.25 t), SMC (16)",
                                       SIM_LAW_SMC);
    t->cfg.ref.amp_mm = 50.0;
    t = scn_experiment("paper-tracking-smrc",
                       "section 5.2 tracking: r = 50 sin(2 pi 0.25 t), SMRC (18)", SIM_LAW_SMRC);
    t->cfg.ref.amp_mm = 50.0;

    /* The same experiments on the physical axis: friction and cogging are the disturbance,
     * the command is volts into the amplifier (+-10 V), the law keeps the paper's model. */
    static const char *const pm_names[3] = {"pmslm-positioning", "pmslm-tracking-smc",
                                            "pmslm-tracking-smrc"};
    static const char *const pm_what[3] = {
        "section 5.2 positioning on the pmslm axis: S-curve 0 -> 40 mm, SMC (16)",
        "section 5.2 tracking on the pmslm axis: r = 50 sin(2 pi 0.25 t), SMC (16)",
        "section 5.2 tracking on the pmslm axis: r = 50 sin(2 pi 0.25 t), SMRC (18)"};
    const int paper_first = g_count - 3; /* paper-positioning, -tracking-smc, -tracking-smrc */
    for (int i = 0; i < 3; ++i) {
        sim_scenario_t *m = scn_add(pm_names[i], pm_what[i]);
        m->cfg = g_scn[paper_first + i].cfg;
        m->cfg.name = pm_names[i];
        m->cfg.plant = "pmslm";
        m->cfg.dist_spec = "none";
        m->cfg.u_max = 10.0;
    }
}

const sim_scenario_t *sim_scenario_find(const char *name)
{
    scn_build();
    for (int i = 0; i < g_count; ++i) {
        if (strcmp(g_scn[i].name, name) == 0) {
            return &g_scn[i];
        }
    }
    return NULL;
}

const sim_scenario_t *sim_scenario_at(int i)
{
    scn_build();
    return (i >= 0 && i < g_count) ? &g_scn[i] : NULL;
}
