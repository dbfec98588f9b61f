/* SPDX-License-Identifier: MIT */
/* servo_sim report: the tables the sim workflow prints and the README keeps. */
#include <math.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/smc_bounds.h"
#include "sim/identify.h"
#include "sim/plant.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"

static const char *const k_cases[] = {"paper-case1", "paper-case2", "paper-case3", "paper-case4",
                                      "paper-case5"};

static void report_bounds(void)
{
    printf("Bounds of the switching dynamics, rho = 0.4, Delta = 0.2 (paper vs computed)\n\n");
    printf("| case | eps | delta | AL paper | AL computed | QSM paper | QSM computed | "
           "MDR paper | MDR computed |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < sizeof k_cases / sizeof k_cases[0]; ++i) {
        const sim_scenario_t *s = sim_scenario_find(k_cases[i]);
        const reaching_law_t law = {(float)s->cfg.rho, (float)s->cfg.eps, (float)s->cfg.delta};
        smc_bounds_t b;
        (void)smc_bounds_compute(&law, (float)s->cfg.big_delta, &b);
        printf("| %zu | %.2f | %.1f | %.4f | %.4f (%s) | %.4f | %.4f (%s) | %.4f | %.4f (%s) |\n",
               i + 1, s->cfg.eps, s->cfg.delta, s->paper_al, (double)b.al,
               smc_bound_src_name(b.al_src), s->paper_qsm, (double)b.qsm,
               smc_bound_src_name(b.qsm_src), s->paper_mdr, (double)b.mdr,
               smc_bound_src_name(b.mdr_src));
    }
    printf("\n");
}

static int report_cases(void)
{
    printf("Simulated steady state (periods 3..8, SMRC (18) on the identified plant, the paper's "
           "xi)\n\n");
    printf("| case | Delta_QSM | max abs s | max abs s / Delta_QSM | max abs e (mm) | "
           "rms e (mm) |\n");
    printf("|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < sizeof k_cases / sizeof k_cases[0]; ++i) {
        const sim_scenario_t *s = sim_scenario_find(k_cases[i]);
        sim_run_result_t r;
        char err[256];
        if (sim_run(&s->cfg, NULL, &r, err, sizeof err) != 0) {
            fprintf(stderr, "servo_sim report: %s: %s\n", s->name, err);
            return CLI_EXIT_USAGE;
        }
        const reaching_law_t law = {(float)s->cfg.rho, (float)s->cfg.eps, (float)s->cfg.delta};
        smc_bounds_t b;
        (void)smc_bounds_compute(&law, (float)s->cfg.big_delta, &b);
        const double ms = sim_max_from(r.max_abs_s, r.windows, 2);
        printf("| %zu | %.4f | %.4f | %.3f | %.4f | %.4f |\n", i + 1, (double)b.qsm, ms,
               ms / (double)b.qsm, sim_max_from(r.max_abs_e_mm, r.windows, 2),
               sim_max_from(r.rms_e_mm, r.windows, 2));
        sim_run_free(&r);
    }
    printf("\n");
    return 0;
}

/* One row per scenario and controller on the pmslm axis (section 5.2 and the baselines). */
static int report_pmslm(void)
{
    static const struct {
        const char *scenario;
        const char *controller;
        const char *label;
        int32_t steady_from; /* windows skipped */
    } rows[] = {
        {"pmslm-tracking-smc", "smc", "SMC (16), novel law", 2},
        {"pmslm-tracking-smc", "smc-exp", "SMC (16), Gao exponential (delta = 0)", 2},
        {"pmslm-tracking-smrc", "smrc", "SMRC (18), novel law", 2},
        {"pmslm-tracking-smrc", "smrc-exp", "SMRC (18), Gao exponential (delta = 0)", 2},
        {"pmslm-tracking-smc", "pid", "PID + velocity/acceleration feed-forward", 2},
        {"pmslm-positioning", "smc", "SMC (16), novel law", 4},
        {"pmslm-positioning", "smc-exp", "SMC (16), Gao exponential (delta = 0)", 4},
        {"pmslm-positioning", "pid", "PID + velocity/acceleration feed-forward", 4},
    };
    printf("Section 5.2 on the pmslm axis (rho = 0.8, c = -0.5, eps = 0.005, delta = 0.01; "
           "tracking r = 50 sin(2 pi 0.25 t) mm, steady = periods 3..8; positioning 0 -> 40 mm, "
           "steady = t >= 4 s)\n\n");
    printf("| scenario | controller | steady max abs e (um) | steady rms e (um) | "
           "autocorrelation of e at lag N | peak abs u (V) |\n");
    printf("|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; ++i) {
        sim_run_cfg_t cfg = sim_scenario_find(rows[i].scenario)->cfg;
        (void)sim_controller_apply(rows[i].controller, &cfg);
        sim_run_result_t r;
        char err[256];
        if (sim_run(&cfg, NULL, &r, err, sizeof err) != 0) {
            fprintf(stderr, "servo_sim report: %s: %s\n", rows[i].scenario, err);
            return CLI_EXIT_USAGE;
        }
        const sim_steady_t st = sim_steady(&r, cfg.n_period, rows[i].steady_from);
        printf("| %s | %s | %.1f | %.2f | %.2f | %.2f |\n", rows[i].scenario, rows[i].label,
               st.max_abs_e_mm * 1e3, st.rms_e_mm * 1e3, st.acf_lag_n, st.max_abs_u);
        sim_run_free(&r);
    }
    printf("\n");
    return 0;
}

/* The ARX(2,2) fit of a PRBS run on the pmslm axis against the paper's identified model. */
static int report_identify(void)
{
    enum { N_ID = 3000 };
    static double u[N_ID], y[N_ID];
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7, N_ID, PLANT_PAPER_TS_S);
    ident_result_t f;
    char err[256];
    if (ident_log_plant("pmslm", &x, N_ID, 0.0, 7, u, y) != 0 ||
        ident_arx22(u, y, N_ID, &f, err, sizeof err) != 0) {
        fprintf(stderr, "servo_sim report: identification failed\n");
        return CLI_EXIT_USAGE;
    }
    printf("ARX(2,2) identified on the pmslm axis (PRBS +-1 V, 2 samples per bit, 30 s) vs the "
           "paper\n\n");
    printf("| | a1 | a2 | b1 | b2 | residual rms (um) | R^2 of the increment |\n");
    printf("|---|---|---|---|---|---|---|\n");
    printf("| paper | %.4f | %.4f | %.4f | %.4f | | |\n", PLANT_PAPER_A1, PLANT_PAPER_A2,
           PLANT_PAPER_B1, PLANT_PAPER_B2);
    printf("| pmslm | %.4f | %.4f | %.4f | %.4f | %.1f | %.5f |\n", f.model.a[0], f.model.a[1],
           f.model.b[0], f.model.b[1], f.residual_rms_mm * 1e3, f.r2_increment);
    printf("\n");
    return 0;
}

int cmd_report(int argc, char **argv)
{
    if (argc > 1) {
        cli_fail("report", "takes no options (got '%s')", argv[1]);
    }
    report_bounds();
    const int rc = report_cases();
    if (rc != 0) {
        return rc;
    }
    const int rp = report_pmslm();
    return (rp != 0) ? rp : report_identify();
}
