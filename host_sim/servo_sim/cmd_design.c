/* SPDX-License-Identifier: MIT */
/*
 * servo_sim design: the design step of the core (smrc_pp_design.h) on a model file, as JSON:
 * which law runs ((18) or smrc_pp), the surfaces of both lags, the pole, the Q filter and the
 * learning operator's gains, the zeros and which are cancelled, and the bounds restated for the
 * surface (s-band of the reaching law for --Delta1/--Delta, then |e| at lag 1 and lag N).
 * Exit 0 with the design, 1 with {"refused": reason} when the design step refuses the model.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/smc_bounds.h"
#include "servo/smrc_pp_design.h"
#include "sim/identify.h"

static void design_surface(FILE *f, int *first, const char *key, const smrc_pp_surface_t *sf, int32_t ns,
                           int32_t nb)
{
    double s[SMRC_PP_HIST];
    double r[SMRC_PP_ORDER_MAX];
    for (int32_t i = 0; i < ns; ++i) {
        s[i] = sf->s[i];
    }
    for (int32_t j = 0; j < nb; ++j) {
        r[j] = sf->r[j];
    }
    char k[64];
    snprintf(k, sizeof k, "%s_S", key);
    json_karr(f, first, k, s, ns);
    snprintf(k, sizeof k, "%s_R", key);
    json_karr(f, first, k, r, nb);
}

int cmd_design(int argc, char **argv)
{
    const char *cmd = "design";
    const char *model_path = NULL;
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    double ts_opt = 0.0;
    double rho = 0.8, eps = 0.005, delta = 0.01, big_delta = 0.2, big_delta1 = 0.2;
    for (int i = 1; i < argc; ++i) {
        const char *o = argv[i];
        if (strcmp(o, "--model") == 0) {
            model_path = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--ts") == 0) {
            ts_opt = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--pole") == 0) {
            spec.pole_hz = (float)cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--cancel") == 0) {
            spec.cancel_radius = (float)cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--extra-at-pole") == 0) {
            spec.extra_at_pole = 1;
        } else if (strcmp(o, "--q-filter") == 0) {
            const char *v = cli_value(cmd, argc, argv, &i);
            int32_t q = 0;
            if (strcmp(v, "auto") == 0) {
                spec.q_filter = SMRC_PP_Q_AUTO;
            } else if (smrc_q_parse(v, &q) == SERVO_OK) {
                spec.q_filter = q;
            } else {
                cli_fail(cmd, "--q-filter: '%s' is not auto, off, fir3, fir5, fir9 or fir13", v);
            }
        } else if (strcmp(o, "--rho") == 0) {
            rho = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--eps") == 0) {
            eps = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--delta") == 0) {
            delta = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--Delta") == 0) {
            big_delta = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--Delta1") == 0) {
            big_delta1 = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else {
            cli_fail(cmd, "unknown option '%s' (want --model FILE [--ts S] [--pole HZ] [--cancel R] "
                          "[--extra-at-pole] [--q-filter auto|off|fir3|fir5|fir9|fir13] [--rho --eps "
                          "--delta --Delta --Delta1])", o);
        }
    }
    if (model_path == NULL) {
        cli_fail(cmd, "--model FILE is required (a file servo_sim identify --out writes)");
    }
    sim_model_t m;
    double ts_file = 0.0;
    char err[512];
    if (ident_model_load_ts(model_path, &m, &ts_file, err, sizeof err) != 0) {
        cli_fail(cmd, "--model: %s", err);
    }
    const double ts = (ts_opt > 0.0) ? ts_opt : ((ts_file > 0.0) ? ts_file : 0.01);
    smrc_pp_model_t pm;
    sim_model_to_pp(&m, &pm);
    smrc_pp_design_t d;
    const servo_err_t de = smrc_pp_design(&pm, (float)ts, &spec, &d);
    if (de != SERVO_OK) {
        printf("{\"model\": \"%s\", \"ts_s\": %.9g, \"refused\": \"%s\", \"reason_code\": %d}\n",
               model_path, ts, servo_err_name(de), (int)de);
        return 1;
    }
    const reaching_law_t law = {(float)rho, (float)eps, (float)delta};
    smc_bounds_t b1;
    smc_bounds_t bn;
    const int have1 = (smc_bounds_compute(&law, (float)big_delta1, &b1) == SERVO_OK);
    const int haven = (smc_bounds_compute(&law, (float)big_delta, &bn) == SERVO_OK);
    FILE *f = stdout;
    int first = 1;
    fputc('{', f);
    json_ks(f, &first, "model", model_path);
    json_kv(f, &first, "ts_s", ts);
    json_kv(f, &first, "na", (double)m.na);
    json_kv(f, &first, "nb", (double)m.nb);
    json_ks(f, &first, "law", d.use_arx ? "18" : "pp");
    json_kv(f, &first, "pole_hz", d.pole_hz);
    json_kv(f, &first, "z_pole", d.z_pole);
    json_kv(f, &first, "cancel_radius", d.cancel_radius);
    double zr[SMRC_PP_ORDER_MAX];
    double zi[SMRC_PP_ORDER_MAX];
    for (int32_t i = 0; i < d.n_zeros; ++i) {
        zr[i] = d.zero_re[i];
        zi[i] = d.zero_im[i];
    }
    json_karr(f, &first, "zeros_re", zr, d.n_zeros);
    json_karr(f, &first, "zeros_im", zi, d.n_zeros);
    json_kv(f, &first, "zeros_cancelled", (double)d.n_cancelled);
    design_surface(f, &first, "lag1", &d.lag1, m.na + 1, m.nb);
    design_surface(f, &first, "lagN", &d.lagn, m.na, m.nb);
    const char *qn = smrc_q_name(d.q_filter);
    json_ks(f, &first, "q_filter", (qn != NULL) ? qn : "?");
    double lq[SMRC_Q_COUNT];
    for (int32_t q = 0; q < (int32_t)SMRC_Q_COUNT; ++q) {
        lq[q] = d.learn_q[q];
    }
    json_karr(f, &first, "max_QH_by_q", lq, (int32_t)SMRC_Q_COUNT);
    json_kv(f, &first, "max_QH", d.learn);
    json_kv(f, &first, "l1_QH", d.h1);
    json_kv(f, &first, "e_per_s_lag1", d.e_s1);
    json_kv(f, &first, "e_per_delta_lag1", d.e_d1);
    json_kv(f, &first, "e_per_s_lagN", d.e_sn);
    json_kv(f, &first, "e_per_delta_lagN", d.e_dn);
    json_kv(f, &first, "s_band_lag1_mm", have1 ? (double)b1.qsm : NAN);
    json_kv(f, &first, "s_band_lagN_mm", haven ? (double)bn.qsm : NAN);
    json_kv(f, &first, "e_bound_lag1_mm",
            have1 ? (double)smrc_pp_e_bound_lag1(&d, b1.qsm, (float)big_delta1) : NAN);
    const float en = haven ? smrc_pp_e_bound_lagn(&d, bn.qsm, (float)big_delta) : -1.0f;
    json_kv(f, &first, "e_bound_lagN_mm", (en >= 0.0f) ? (double)en : NAN);
    fputs("}\n", f);
    return 0;
}
