/* SPDX-License-Identifier: MIT */
/* servo_sim run: one closed-loop simulation, JSON summary on stdout, optional CSV trace.
 * --params FILE: the drive's parameter set (its defaults, then the file; sim/params_file.h says
 * which parameters map to what and which have no counterpart in a run) sets the law. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/servo_config.h"
#include "servo/smc_bounds.h"
#include "servo/smrc_period.h"
#include "sim/identify.h"
#include "sim/params_file.h"
#include "sim/plants.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"

/* Windows before the steady-state statistics start: the first period runs the start-up SMC
 * and the second lets the SMRC's transient die out (|s| shrinks by (1-rho) per step). */
#define RUN_STEADY_FROM_WINDOW 2

static void parse_c(const char *cmd, const char *text, sim_run_cfg_t *cfg)
{
    const char *comma = strchr(text, ',');
    if (comma == NULL) {
        /* The paper writes the scalar c = -0.5 for c^T = [c, 1]. */
        cfg->c1 = cli_double(cmd, "--c", text);
        cfg->c2 = 1.0;
        return;
    }
    char buf[64];
    const size_t n = (size_t)(comma - text);
    if (n >= sizeof buf) {
        cli_fail(cmd, "--c: '%s' is not C1,C2", text);
    }
    memcpy(buf, text, n);
    buf[n] = '\0';
    cfg->c1 = cli_double(cmd, "--c", buf);
    cfg->c2 = cli_double(cmd, "--c", comma + 1);
}

static void run_print_json(FILE *f, const sim_run_cfg_t *cfg, const sim_run_result_t *r)
{
    const reaching_law_t law = {(float)cfg->rho, (float)cfg->eps, (float)cfg->delta};
    smc_bounds_t b;
    const int have_b = (smc_bounds_compute(&law, (float)cfg->big_delta, &b) == SERVO_OK);
    int first = 1;
    fputc('{', f);
    json_ks(f, &first, "scenario", cfg->name);
    json_ks(f, &first, "plant", cfg->plant);
    json_ks(f, &first, "law", sim_law_name(cfg->law));
    json_kv(f, &first, "rho", cfg->rho);
    json_kv(f, &first, "eps", cfg->eps);
    json_kv(f, &first, "delta", cfg->delta);
    json_kv(f, &first, "dstar", cfg->dstar);
    json_kv(f, &first, "Delta", cfg->big_delta);
    const double c[2] = {cfg->c1, cfg->c2};
    json_karr(f, &first, "c", c, 2);
    json_kv(f, &first, "N", (double)cfg->n_period + cfg->n_frac);
    const char *qn = smrc_q_name(cfg->q_filter);
    json_ks(f, &first, "q_filter", (qn != NULL) ? qn : "?");
    json_ks(f, &first, "interp", (cfg->interp == SMRC_INTERP_CUBIC) ? "cubic" : "linear");
    json_kv(f, &first, "periods", (double)cfg->periods);
    json_kv(f, &first, "AL", have_b ? (double)b.al : NAN);
    json_kv(f, &first, "QSM", have_b ? (double)b.qsm : NAN);
    json_kv(f, &first, "MDR", have_b ? (double)b.mdr : NAN);
    json_kv(f, &first, "first_smrc_k", (double)r->first_smrc_k);
    json_ks(f, &first, "form", (r->form_used == SIM_FORM_PP) ? "pp" : "18");
    json_kv(f, &first, "pole_hz", r->pole_hz_used);
    const char *qu = smrc_q_name(r->q_used);
    json_ks(f, &first, "q_used", (qu != NULL) ? qu : "?");
    json_kv(f, &first, "max_abs_u", r->max_abs_u);
    json_kv(f, &first, "steady_from_window", (double)RUN_STEADY_FROM_WINDOW);
    json_kv(f, &first, "steady_max_abs_s",
            sim_max_from(r->max_abs_s, r->windows, RUN_STEADY_FROM_WINDOW));
    json_kv(f, &first, "steady_max_abs_e_mm",
            sim_max_from(r->max_abs_e_mm, r->windows, RUN_STEADY_FROM_WINDOW));
    json_kv(f, &first, "steady_rms_e_mm",
            sim_max_from(r->rms_e_mm, r->windows, RUN_STEADY_FROM_WINDOW));
    const sim_steady_t st = sim_steady(r, cfg->n_period, RUN_STEADY_FROM_WINDOW);
    json_kv(f, &first, "steady_acf_lag_N", st.acf_lag_n);
    /* a1..a_na then b1..b_nb: [a1, a2, b1, b2] for the ARX(2,2) model. */
    double model[2 * SIM_ARX_ORDER_MAX];
    int32_t nm = 0;
    for (int32_t j = 0; j < cfg->model.na && j < SIM_ARX_ORDER_MAX; ++j) {
        model[nm++] = cfg->model.a[j];
    }
    for (int32_t j = 0; j < cfg->model.nb && j < SIM_ARX_ORDER_MAX; ++j) {
        model[nm++] = cfg->model.b[j];
    }
    json_karr(f, &first, "model", model, nm);
    json_karr(f, &first, "max_abs_s", r->max_abs_s, r->windows);
    json_karr(f, &first, "max_abs_e_mm", r->max_abs_e_mm, r->windows);
    json_karr(f, &first, "rms_e_mm", r->rms_e_mm, r->windows);
    fputs("}\n", f);
}

/* --compare smc,smrc,pid,...: the same run under each controller; one JSON object with the
 * array "compare" of per-controller summaries. --csv FILE writes FILE.<controller>.csv. */
static int run_compare(const char *cmd, const sim_run_cfg_t *base, const char *list,
                       const char *csv_path)
{
    char names[256];
    if (strlen(list) >= sizeof names) {
        cli_fail(cmd, "--compare: list too long");
    }
    strcpy(names, list);
    sim_run_cfg_t cfgs[8];
    const char *labels[8];
    int n = 0;
    for (char *tok = strtok(names, ","); tok != NULL; tok = strtok(NULL, ",")) {
        if (n == 8) {
            cli_fail(cmd, "--compare: at most 8 controllers");
        }
        cfgs[n] = *base;
        if (sim_controller_apply(tok, &cfgs[n]) != 0) {
            cli_fail(cmd, "--compare: '%s' is not smc, smrc, smc-exp, smrc-exp or pid", tok);
        }
        labels[n++] = tok;
    }
    if (n == 0) {
        cli_fail(cmd, "--compare: empty list");
    }
    printf("{\"scenario\": \"%s\", \"compare\": [", base->name);
    for (int j = 0; j < n; ++j) {
        FILE *csv = NULL;
        if (csv_path != NULL) {
            char path[1024];
            snprintf(path, sizeof path, "%s.%s.csv", csv_path, labels[j]);
            csv = fopen(path, "w");
            if (csv == NULL) {
                cli_fail(cmd, "--csv: cannot write '%s': %s", path, strerror(errno));
            }
        }
        sim_run_result_t res;
        char err[512];
        const int rc = sim_run(&cfgs[j], csv, &res, err, sizeof err);
        if (csv != NULL) {
            fclose(csv);
        }
        if (rc != 0) {
            cli_fail(cmd, "%s: %s", labels[j], err);
        }
        printf("%s{\"controller\": \"%s\", \"run\": ", (j > 0) ? ", " : "", labels[j]);
        run_print_json(stdout, &cfgs[j], &res);
        fputc('}', stdout);
        sim_run_free(&res);
    }
    printf("]}\n");
    return 0;
}

/* The law's period from N samples (a whole number, or not: then N = n_period + n_frac, read by
 * interpolation); refused outside 1..SERVO_N_MAX, or below 2 when not whole. */
static void run_set_period(const char *cmd, double n, sim_run_cfg_t *cfg)
{
    if (!(n >= 1.0) || !(n <= (double)SERVO_N_MAX)) {
        cli_fail(cmd, "--N: %g samples per period is outside 1..%d", n, SERVO_N_MAX);
    }
    const double whole = floor(n);
    /* Within 1e-9 of a whole number it is one (a decimal 1/(f Ts) carries rounding). */
    if (n - whole < 1e-9 * n) {
        cfg->n_period = (int32_t)whole;
        cfg->n_frac = 0.0;
    } else if (whole + 1.0 - n < 1e-9 * n) {
        cfg->n_period = (int32_t)whole + 1;
        cfg->n_frac = 0.0;
    } else if (n < 2.0) {
        cli_fail(cmd, "--N: a period that is not whole must be at least 2 samples (got %g)", n);
    } else {
        cfg->n_period = (int32_t)whole;
        cfg->n_frac = n - whole;
    }
}

static void run_usage(FILE *f)
{
    fprintf(f,
            "usage: servo_sim run [--scenario NAME] [--plant paper|pmslm] [--law smrc|smc|pid]\n"
            "                     [--rho R] [--eps E] [--delta D] [--Delta X] [--dstar D] [--c C1[,C2]]\n"
            "                     [--N SAMPLES] [--periods P] [--reference SPEC] [--disturbance SPEC]\n"
            "                     [--interp linear|cubic] [--q-filter off|fir3|fir5|fir9|fir13] [--umax U]\n"
            "                     [--model FILE] [--form auto|18|pp] [--pole HZ] [--cancel R]\n"
            "                     [--params FILE] [--axis NAME=VALUE ...] [--y0 MM] [--pid-tuned]\n"
            "                     [--compare LIST] [--csv FILE]\n"
            "--params FILE: the drive's parameter file (name = value lines, servo_sim commission --out\n"
            "writes one): the drive's defaults, then the file, checked as the drive checks them (a bad\n"
            "file: FILE:LINE: reason, status 2). It sets the model, the law's form, pole and Q filter,\n"
            "rho, eps, delta, c1, d* and Delta (dstar_mm, big_delta_mm for the SMRC; d1star_mm,\n"
            "big_delta1_mm for the SMC) and the clamp (cmd_limit_v); ctrl_rate_hz must be 0 or the\n"
            "plant's rate. The drive's supervision (limits, monitors, profile, link, encoder\n"
            "resolution) has no counterpart in a run: accepted and ignored. Not with --model, --rho,\n"
            "--eps, --delta, --Delta, --dstar, --c, --q-filter, --umax, --form, --pole or --cancel.\n");
}

int cmd_run(int argc, char **argv)
{
    const char *cmd = "run";
    sim_run_cfg_t cfg;
    sim_run_defaults(&cfg);
    const char *csv_path = NULL;
    const char *compare = NULL;
    const char *params_path = NULL;
    const char *law_opt = NULL; /* the first option --params sets too (refused together) */
    int n_given = 0;
    /* A scenario sets the base; explicit options after it (or before) override it. */
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--scenario") == 0) {
            const char *name = cli_value(cmd, argc, argv, &i);
            const sim_scenario_t *s = sim_scenario_find(name);
            if (s == NULL) {
                fprintf(stderr, "servo_sim run: unknown scenario '%s'; known:", name);
                for (int j = 0; sim_scenario_at(j) != NULL; ++j) {
                    fprintf(stderr, " %s", sim_scenario_at(j)->name);
                }
                fputc('\n', stderr);
                return CLI_EXIT_USAGE;
            }
            cfg = s->cfg;
        }
    }
    for (int i = 1; i < argc; ++i) {
        const char *o = argv[i];
        if (strcmp(o, "--scenario") == 0) {
            (void)cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--plant") == 0) {
            cfg.plant = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--law") == 0) {
            const char *v = cli_value(cmd, argc, argv, &i);
            if (sim_law_parse(v, &cfg.law) != 0) {
                cli_fail(cmd, "--law: '%s' is not smrc, smc or pid", v);
            }
        } else if (strcmp(o, "--rho") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.rho = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--eps") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.eps = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--delta") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.delta = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--Delta") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.big_delta = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--dstar") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.dstar = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--c") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            parse_c(cmd, cli_value(cmd, argc, argv, &i), &cfg);
        } else if (strcmp(o, "--N") == 0) {
            run_set_period(cmd, cli_double(cmd, o, cli_value(cmd, argc, argv, &i)), &cfg);
            n_given = 1;
        } else if (strcmp(o, "--interp") == 0) {
            const char *v = cli_value(cmd, argc, argv, &i);
            if (strcmp(v, "linear") == 0) {
                cfg.interp = SMRC_INTERP_LINEAR;
            } else if (strcmp(v, "cubic") == 0) {
                cfg.interp = SMRC_INTERP_CUBIC;
            } else {
                cli_fail(cmd, "--interp: '%s' is not linear or cubic", v);
            }
        } else if (strcmp(o, "--q-filter") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            const char *v = cli_value(cmd, argc, argv, &i);
            if (smrc_q_parse(v, &cfg.q_filter) != SERVO_OK) {
                cli_fail(cmd, "--q-filter: '%s' is not off, fir3, fir5, fir9 or fir13", v);
            }
        } else if (strcmp(o, "--periods") == 0) {
            cfg.periods = cli_int(cmd, o, cli_value(cmd, argc, argv, &i), 1, 100000);
        } else if (strcmp(o, "--umax") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.u_max = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
            if (!(cfg.u_max > 0.0)) {
                cli_fail(cmd, "--umax must be > 0");
            }
        } else if (strcmp(o, "--reference") == 0) {
            char err[256];
            if (ref_parse(cli_value(cmd, argc, argv, &i), &cfg.ref, err, sizeof err) != 0) {
                cli_fail(cmd, "%s", err);
            }
        } else if (strcmp(o, "--axis") == 0) {
            cli_axis(cmd, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--y0") == 0) {
            cfg.y0_offset_mm = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--model") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            char err[512];
            if (ident_model_load_ts(cli_value(cmd, argc, argv, &i), &cfg.model, &cfg.model_ts_s,
                                    err, sizeof err) != 0) {
                cli_fail(cmd, "--model: %s", err);
            }
        } else if (strcmp(o, "--form") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            const char *v = cli_value(cmd, argc, argv, &i);
            if (strcmp(v, "auto") == 0) {
                cfg.form = SIM_FORM_AUTO;
            } else if (strcmp(v, "18") == 0) {
                cfg.form = SIM_FORM_18;
            } else if (strcmp(v, "pp") == 0) {
                cfg.form = SIM_FORM_PP;
            } else {
                cli_fail(cmd, "--form: '%s' is not auto, 18 or pp", v);
            }
        } else if (strcmp(o, "--pole") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.pole_hz = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
            if (!(cfg.pole_hz >= 0.0)) {
                cli_fail(cmd, "--pole must be >= 0 Hz (0: the design's rule)");
            }
        } else if (strcmp(o, "--cancel") == 0) {
            law_opt = (law_opt == NULL) ? o : law_opt;
            cfg.cancel_radius = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
            if (!(cfg.cancel_radius >= 0.0 && cfg.cancel_radius < 1.0)) {
                cli_fail(cmd, "--cancel must be in [0, 1)");
            }
        } else if (strcmp(o, "--pid-tuned") == 0) {
            cfg.pid_tuned = 1;
        } else if (strcmp(o, "--compare") == 0) {
            compare = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--disturbance") == 0) {
            cfg.dist_spec = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--csv") == 0) {
            csv_path = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--params") == 0) {
            params_path = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--help") == 0 || strcmp(o, "-h") == 0) {
            run_usage(stdout);
            return 0;
        } else {
            run_usage(stderr);
            cli_fail(cmd, "unknown option '%s'", o);
        }
    }
    if (params_path != NULL) {
        if (law_opt != NULL) {
            cli_fail(cmd, "%s and --params: the parameter file sets the law, its gains and model; "
                          "give one of them", law_opt);
        }
        plant_t plant;
        if (sim_plant_open(cfg.plant, &plant) != 0) {
            cli_fail(cmd, "--plant: '%s' is not one of %s", cfg.plant, sim_plant_names());
        }
        static params_file_t pf;
        char err[1024];
        if (params_file_read(params_path, (int32_t)lround(1.0 / plant.ts_s), &pf, err, sizeof err) != 0 ||
            params_file_run_cfg(&pf, plant.ts_s, &cfg, err, sizeof err) != 0) {
            cli_fail(cmd, "--params: %s", err);
        }
    }
    if (!n_given && cfg.ref.kind == REF_SINE) {
        /* N follows the reference's period at the plant's control period. */
        plant_t plant;
        if (sim_plant_open(cfg.plant, &plant) != 0) {
            cli_fail(cmd, "--plant: '%s' is not one of %s", cfg.plant, sim_plant_names());
        }
        const int32_t n = ref_period_samples(&cfg.ref, plant.ts_s);
        if (n > 0) {
            cfg.n_period = n;
            cfg.n_frac = 0.0;
        } else {
            /* Not a whole number of ticks: the law reads the period by interpolation. */
            run_set_period(cmd, 1.0 / (cfg.ref.freq_hz * plant.ts_s), &cfg);
        }
    }
    if (compare != NULL) {
        return run_compare(cmd, &cfg, compare, csv_path);
    }
    FILE *csv = NULL;
    if (csv_path != NULL) {
        csv = fopen(csv_path, "w");
        if (csv == NULL) {
            cli_fail(cmd, "--csv: cannot write '%s': %s", csv_path, strerror(errno));
        }
    }
    sim_run_result_t res;
    char err[512];
    const int rc = sim_run(&cfg, csv, &res, err, sizeof err);
    if (csv != NULL) {
        fclose(csv);
    }
    if (rc != 0) {
        cli_fail(cmd, "%s", err);
    }
    run_print_json(stdout, &cfg, &res);
    sim_run_free(&res);
    return 0;
}
