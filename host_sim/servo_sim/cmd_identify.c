/* SPDX-License-Identifier: MIT */
/* servo_sim identify: ARX(2,2) least squares from an excitation run or a CSV of u and y. */
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "sim/identify.h"
#include "sim/plants.h"

static void id_json(const char *source, int32_t samples, const ident_result_t *f)
{
    int first = 1;
    fputc('{', stdout);
    json_ks(stdout, &first, "source", source);
    json_kv(stdout, &first, "samples", (double)samples);
    json_kv(stdout, &first, "a1", f->model.a1);
    json_kv(stdout, &first, "a2", f->model.a2);
    json_kv(stdout, &first, "b1", f->model.b1);
    json_kv(stdout, &first, "b2", f->model.b2);
    json_karr(stdout, &first, "std_err", f->std_err, 4);
    json_kv(stdout, &first, "residual_rms_mm", f->residual_rms_mm);
    json_kv(stdout, &first, "r2_increment", f->r2_increment);
    json_kv(stdout, &first, "nrmse_increment", f->nrmse_increment);
    const double paper[4] = {PLANT_PAPER_A1, PLANT_PAPER_A2, PLANT_PAPER_B1, PLANT_PAPER_B2};
    json_karr(stdout, &first, "paper", paper, 4);
    fputs("}\n", stdout);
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
    int32_t hold = 2;
    int32_t samples = 3000;
    int32_t seed = 7;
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
                          "--samples --seed --noise --trace --csv --out)", o);
        }
    }
    char err[512];
    char source[300];
    double *u = NULL;
    double *y = NULL;
    int32_t n = 0;
    if (csv_in != NULL) {
        if (ident_csv_load(csv_in, &u, &y, &n, err, sizeof err) != 0) {
            cli_fail(cmd, "%s", err);
        }
        snprintf(source, sizeof source, "csv:%s", csv_in);
    } else {
        plant_t plant;
        if (sim_plant_open(plant_name, &plant) != 0) {
            cli_fail(cmd, "--plant: '%s' is not one of %s", plant_name, sim_plant_names());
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
    ident_result_t fit;
    const int rc = ident_arx22(u, y, n, &fit, err, sizeof err);
    free(u);
    free(y);
    if (rc != 0) {
        cli_fail(cmd, "%s: %s", source, err);
    }
    if (out_path != NULL && ident_model_save(out_path, &fit, source, err, sizeof err) != 0) {
        cli_fail(cmd, "--out: %s", err);
    }
    id_json(source, n, &fit);
    return 0;
}
