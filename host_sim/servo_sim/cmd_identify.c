/* SPDX-License-Identifier: MIT */
/* servo_sim identify: ARX(na, nb) least squares, the order chosen by validation and the design
 * step (--order auto, sim/ident_order.h), by validation alone (--order nrmse) or given, from an
 * excitation run or a CSV of u and y. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "sim/ident_order.h"
#include "sim/identify.h"
#include "sim/plants.h"

/* Default excitation, in seconds (the sample counts follow from the plant's Ts). */
#define ID_BIT_S 0.02
#define ID_RUN_S 30.0

/* "key": [[re, im], ...] of the model's zeros. */
static void id_zeros(const sim_model_t *m, int *first)
{
    double re[SIM_ARX_ORDER_MAX], im[SIM_ARX_ORDER_MAX];
    const int nz = ident_model_zeros(m, re, im);
    fprintf(stdout, "%s\"zeros\": [", *first ? "" : ", ");
    *first = 0;
    for (int i = 0; i < nz; ++i) {
        fputs((i > 0) ? ", [" : "[", stdout);
        json_num(stdout, re[i]);
        fputs(", ", stdout);
        json_num(stdout, im[i]);
        fputc(']', stdout);
    }
    fputc(']', stdout);
}

static void id_json(const char *source, int32_t samples, double ts_s, const ident_result_t *f,
                    double validation_nrmse, int32_t fit_samples, const ident_select_t *sel,
                    const ident_order_t *ord)
{
    int first = 1;
    const sim_model_t *m = &f->model;
    fputc('{', stdout);
    json_ks(stdout, &first, "source", source);
    json_kv(stdout, &first, "samples", (double)samples);
    json_kv(stdout, &first, "ts_s", ts_s);
    json_ks(stdout, &first, "order", (ord != NULL) ? "auto" : ((sel != NULL) ? "nrmse" : "fixed"));
    json_kv(stdout, &first, "na", (double)m->na);
    json_kv(stdout, &first, "nb", (double)m->nb);
    json_karr(stdout, &first, "a", m->a, m->na);
    json_karr(stdout, &first, "b", m->b, m->nb);
    json_karr(stdout, &first, "std_err", f->std_err, m->na + m->nb);
    id_zeros(m, &first);
    json_kv(stdout, &first, "residual_rms_mm", f->residual_rms_mm);
    json_kv(stdout, &first, "r2_increment", f->r2_increment);
    json_kv(stdout, &first, "nrmse_increment", f->nrmse_increment);
    json_kv(stdout, &first, "fit_samples", (double)fit_samples);
    json_kv(stdout, &first, "validation_nrmse", validation_nrmse);
    if (sel != NULL) {
        fputs(", \"candidates\": [", stdout);
        for (int32_t i = 0; i < sel->count; ++i) {
            const ident_candidate_t *c = &sel->cand[i];
            fprintf(stdout, "%s{\"na\": %ld, \"nb\": %ld, \"nrmse\": ", (i > 0) ? ", " : "",
                    (long)c->na, (long)c->nb);
            json_num(stdout, c->nrmse);
            if (ord != NULL) {
                fprintf(stdout, ", \"design\": \"%s\"", ident_design_verdict_name(ord->verdict[i]));
                if (ord->verdict[i] == IDENT_DESIGN_REFUSED) {
                    fprintf(stdout, ", \"reason_code\": %ld", (long)ord->reason[i]);
                }
            }
            fputc('}', stdout);
        }
        fputc(']', stdout);
        const ident_candidate_t *nc = &sel->cand[(ord != NULL) ? ord->nrmse_choice : sel->chosen];
        fprintf(stdout, ", \"nrmse_choice\": [%ld, %ld]", (long)nc->na, (long)nc->nb);
        if (ord != NULL) {
            json_kv(stdout, &first, "clean_candidates", (double)ord->clean_count);
        }
    }
    const double paper[4] = {PLANT_PAPER_A1, PLANT_PAPER_A2, PLANT_PAPER_B1, PLANT_PAPER_B2};
    json_karr(stdout, &first, "paper", paper, 4);
    fputs("}\n", stdout);
}

/* --order auto | nrmse | NA,NB (auto: na = nb = 0; nrmse: na = nb = -1) */
static void id_order(const char *cmd, const char *v, int32_t *na, int32_t *nb)
{
    if (strcmp(v, "auto") == 0 || strcmp(v, "nrmse") == 0) {
        *na = (v[0] == 'a') ? 0 : -1;
        *nb = *na;
        return;
    }
    char *end = NULL;
    errno = 0;
    const long a = strtol(v, &end, 10);
    if (end != v && *end == ',' && errno == 0) {
        const char *w = end + 1;
        const long b = strtol(w, &end, 10);
        if (end != w && *end == '\0' && errno == 0 && a >= 1 && a <= SIM_ARX_ORDER_MAX &&
            b >= 1 && b <= SIM_ARX_ORDER_MAX) {
            *na = (int32_t)a;
            *nb = (int32_t)b;
            return;
        }
    }
    cli_fail(cmd, "--order: '%s' is not auto, nrmse or NA,NB with NA, NB in 1..%d", v,
             SIM_ARX_ORDER_MAX);
}

int cmd_identify(int argc, char **argv)
{
    const char *cmd = "identify";
    const char *plant_name = "pmslm";
    const char *csv_in = NULL;
    const char *out_path = NULL;
    const char *trace_path = NULL;
    ident_excite_t kind = IDENT_PRBS;
    double amp = 1.0;
    double noise = 0.0;
    int32_t hold = 0;    /* 0: the default for the plant's rate (id_defaults) */
    int32_t samples = 0; /* 0: likewise */
    int32_t seed = 7;
    int32_t na = 0, nb = 0; /* 0: auto */
    for (int i = 1; i < argc; ++i) {
        const char *o = argv[i];
        if (strcmp(o, "--plant") == 0) {
            plant_name = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--axis") == 0) {
            cli_axis(cmd, cli_value(cmd, argc, argv, &i));
        } else if (strcmp(o, "--csv") == 0) {
            csv_in = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--out") == 0) {
            out_path = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--trace") == 0) {
            trace_path = cli_value(cmd, argc, argv, &i);
        } else if (strcmp(o, "--order") == 0) {
            id_order(cmd, cli_value(cmd, argc, argv, &i), &na, &nb);
        } else if (strcmp(o, "--excite") == 0) {
            const char *v = cli_value(cmd, argc, argv, &i);
            if (strcmp(v, "prbs") == 0) {
                kind = IDENT_PRBS;
            } else if (strcmp(v, "chirp") == 0) {
                kind = IDENT_CHIRP;
            } else {
                cli_fail(cmd, "--excite: '%s' is not prbs or chirp", v);
            }
        } else if (strcmp(o, "--amp") == 0) {
            amp = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
            if (!(amp > 0.0 && amp <= 10.0)) {
                cli_fail(cmd, "--amp must be in (0, 10] V");
            }
        } else if (strcmp(o, "--noise") == 0) {
            noise = cli_double(cmd, o, cli_value(cmd, argc, argv, &i));
            if (noise < 0.0) {
                cli_fail(cmd, "--noise must be >= 0");
            }
        } else if (strcmp(o, "--hold") == 0) {
            hold = cli_int(cmd, o, cli_value(cmd, argc, argv, &i), 1, 1000);
        } else if (strcmp(o, "--samples") == 0) {
            samples = cli_int(cmd, o, cli_value(cmd, argc, argv, &i), 8, 10000000);
        } else if (strcmp(o, "--seed") == 0) {
            seed = cli_int(cmd, o, cli_value(cmd, argc, argv, &i), 0, INT32_MAX);
        } else {
            cli_fail(cmd, "unknown option '%s' (want --plant --axis --excite --amp --hold "
                          "--samples --seed --noise --order --trace --csv --out)", o);
        }
    }
    char err[512];
    char source[300];
    double *u = NULL;
    double *y = NULL;
    int32_t n = 0;
    /* The rate: of the plant run, or (--csv) the rate the CSV is taken to be logged at, that of
     * --plant's axis (default 0.01 s), written as the model file's ts_s. */
    plant_t plant;
    if (sim_plant_open(plant_name, &plant) != 0) {
        cli_fail(cmd, "--plant: '%s' is not one of %s", plant_name, sim_plant_names());
    }
    const double ts_s = plant.ts_s;
    if (csv_in != NULL) {
        if (ident_csv_load(csv_in, &u, &y, &n, err, sizeof err) != 0) {
            cli_fail(cmd, "%s", err);
        }
        snprintf(source, sizeof source, "csv:%s", csv_in);
    } else {
        /* Defaults: the same experiment in physical time at any rate, a PRBS bit of 20 ms and a
         * 30 s run (at the paper's 100 Hz: 2 samples per bit, 3000 samples, as always). At
         * 1 kHz and 10 kHz a fixed 2 x 3000 samples would be 2 ms / 3 s and 0.2 ms / 0.3 s: too
         * short to see the velocity loop's slow pole (PI zero at 92 1/s), and at 10 kHz the
         * position increment (0.5 counts RMS) is the encoder's quantisation. */
        if (hold <= 0) {
            const long h = lround(ID_BIT_S / plant.ts_s);
            hold = (int32_t)((h < 1) ? 1 : (h > 1000) ? 1000 : h);
        }
        if (samples <= 0) {
            const double ns = floor(ID_RUN_S / plant.ts_s + 0.5);
            samples = (int32_t)((ns < 8.0) ? 8.0 : (ns > 10000000.0) ? 10000000.0 : ns);
        }
        n = samples;
        u = malloc((size_t)n * sizeof *u);
        y = malloc((size_t)n * sizeof *y);
        if (u == NULL || y == NULL) {
            cli_fail(cmd, "out of memory for %ld samples", (long)n);
        }
        ident_excitation_t x;
        ident_excitation_init(&x, kind, amp, hold, (uint32_t)seed, n, plant.ts_s);
        (void)ident_log_plant(plant_name, &x, n, noise, (uint32_t)seed, u, y);
        snprintf(source, sizeof source, "%s:%s", plant_name,
                 (kind == IDENT_PRBS) ? "prbs" : "chirp");
    }
    if (trace_path != NULL) {
        FILE *f = fopen(trace_path, "w");
        if (f == NULL) {
            cli_fail(cmd, "--trace: cannot write '%s': %s", trace_path, strerror(errno));
        }
        fprintf(f, "k,u,y_mm\n");
        for (int32_t k = 0; k < n; ++k) {
            fprintf(f, "%ld,%.9g,%.9g\n", (long)k, u[k], y[k]);
        }
        fclose(f);
    }
    static ident_select_t sel;
    ident_result_t fit;
    double vnrmse = NAN;
    const int32_t n_fit = (int32_t)floor(IDENT_FIT_FRACTION_DEFAULT * (double)n);
    int rc;
    static ident_order_t ord;
    if (na <= 0) {
        rc = ident_arx_select(u, y, n, SIM_ARX_ORDER_MAX, SIM_ARX_ORDER_MAX,
                              IDENT_FIT_FRACTION_DEFAULT, &sel, err, sizeof err);
        if (rc == 0 && na == 0) {
            rc = ident_order_choose(u, y, n, ts_s, &sel, &ord, err, sizeof err);
        }
        if (rc == 0) {
            fit = sel.fit;
            vnrmse = sel.validation_nrmse;
        }
    } else {
        rc = ident_arx(u, y, n, na, nb, &fit, err, sizeof err);
        /* The same validation figure as auto's: fit on the first 70 %, free run on the rest. */
        ident_result_t part;
        char why[256];
        if (rc == 0 && n - n_fit >= 8 &&
            ident_arx(u, y, n_fit, na, nb, &part, why, sizeof why) == 0) {
            vnrmse = ident_sim_nrmse(&part.model, u, y, n_fit, n);
        }
    }
    free(u);
    free(y);
    if (rc != 0) {
        cli_fail(cmd, "%s: %s", source, err);
    }
    if (out_path != NULL && ident_model_save(out_path, &fit, ts_s, source, err, sizeof err) != 0) {
        cli_fail(cmd, "--out: %s", err);
    }
    id_json(source, n, ts_s, &fit, vnrmse, n_fit, (na <= 0) ? &sel : NULL, (na == 0) ? &ord : NULL);
    return 0;
}
