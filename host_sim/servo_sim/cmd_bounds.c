/* SPDX-License-Identifier: MIT */
/* servo_sim bounds / tune: section 3's bounds and the eps tuning helper, as JSON. */
#include <math.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/smc_bounds.h"

static const char *regime_name(smc_qsm_regime_t r)
{
    static const char *const names[] = {"exp", "1:U", "2:max(dip,U)", "3:dip", "4:L"};
    return ((int)r >= 0 && (int)r <= 4) ? names[r] : "?";
}

int cmd_bounds(int argc, char **argv)
{
    const char *cmd = "bounds";
    double v[4] = {NAN, NAN, NAN, NAN};
    const char *const opts[4] = {"--rho", "--eps", "--delta", "--Delta"};
    for (int i = 1; i < argc; ++i) {
        int found = 0;
        for (int j = 0; j < 4; ++j) {
            if (strcmp(argv[i], opts[j]) == 0) {
                v[j] = cli_double(cmd, opts[j], cli_value(cmd, argc, argv, &i));
                found = 1;
            }
        }
        if (!found) {
            cli_fail(cmd, "unknown option '%s' (want --rho --eps --delta --Delta)", argv[i]);
        }
    }
    for (int j = 0; j < 4; ++j) {
        if (isnan(v[j])) {
            cli_fail(cmd, "missing %s", opts[j]);
        }
    }
    const reaching_law_t law = {(float)v[0], (float)v[1], (float)v[2]};
    smc_bounds_t b;
    const servo_err_t err = smc_bounds_compute(&law, (float)v[3], &b);
    if (err != SERVO_OK) {
        cli_fail(cmd, "parameters refused: %s (need 0 < rho < 1, eps >= 0, delta >= 0, "
                      "Delta >= 0)", servo_err_name(err));
    }
    int first = 1;
    fputc('{', stdout);
    json_kv(stdout, &first, "rho", v[0]);
    json_kv(stdout, &first, "eps", v[1]);
    json_kv(stdout, &first, "delta", v[2]);
    json_kv(stdout, &first, "Delta", v[3]);
    json_kv(stdout, &first, "U", b.has_ulo ? (double)b.u : NAN);
    json_kv(stdout, &first, "L", b.has_ulo ? (double)b.l : NAN);
    json_kv(stdout, &first, "O", b.has_ulo ? (double)b.o : NAN);
    json_kv(stdout, &first, "AL", (double)b.al);
    json_kv(stdout, &first, "MDR", (double)b.mdr);
    json_kv(stdout, &first, "QSM", (double)b.qsm);
    json_ks(stdout, &first, "AL_from", smc_bound_src_name(b.al_src));
    json_ks(stdout, &first, "MDR_from", smc_bound_src_name(b.mdr_src));
    json_ks(stdout, &first, "QSM_from", smc_bound_src_name(b.qsm_src));
    json_ks(stdout, &first, "QSM_regime", regime_name(b.qsm_regime));
    fputs("}\n", stdout);
    return 0;
}

int cmd_tune(int argc, char **argv)
{
    const char *cmd = "tune";
    double v[3] = {NAN, NAN, NAN};
    const char *const opts[3] = {"--rho", "--delta", "--Delta"};
    for (int i = 1; i < argc; ++i) {
        int found = 0;
        for (int j = 0; j < 3; ++j) {
            if (strcmp(argv[i], opts[j]) == 0) {
                v[j] = cli_double(cmd, opts[j], cli_value(cmd, argc, argv, &i));
                found = 1;
            }
        }
        if (!found) {
            cli_fail(cmd, "unknown option '%s' (want --rho --delta --Delta)", argv[i]);
        }
    }
    for (int j = 0; j < 3; ++j) {
        if (isnan(v[j])) {
            cli_fail(cmd, "missing %s", opts[j]);
        }
    }
    smc_tune_t t;
    const servo_err_t err = smc_bounds_tune_eps((float)v[0], (float)v[1], (float)v[2], &t);
    if (err != SERVO_OK) {
        cli_fail(cmd, "parameters refused: %s (need 0 < rho < 1, delta >= 0, Delta >= 0)",
                 servo_err_name(err));
    }
    int first = 1;
    fputc('{', stdout);
    json_kv(stdout, &first, "rho", v[0]);
    json_kv(stdout, &first, "delta", v[1]);
    json_kv(stdout, &first, "Delta", v[2]);
    json_kv(stdout, &first, "eps", (double)t.eps);
    json_kv(stdout, &first, "QSM", (double)t.qsm);
    json_ks(stdout, &first, "QSM_regime", regime_name(t.regime));
    json_kv(stdout, &first, "eps_AL_min", (double)t.eps_al_min);
    fputs("}\n", stdout);
    return 0;
}
