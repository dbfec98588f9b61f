/* SPDX-License-Identifier: MIT */
/* servo_sim report: the tables the sim workflow prints and the README keeps. */
#include <math.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/smc_bounds.h"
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

int cmd_report(int argc, char **argv)
{
    if (argc > 1) {
        cli_fail("report", "takes no options (got '%s')", argv[1]);
    }
    report_bounds();
    return report_cases();
}
