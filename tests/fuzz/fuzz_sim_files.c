/* SPDX-License-Identifier: MIT */
/*
 * Fuzz target: the file readers of servo_sim: the model file (ident_model_load: --model, as
 * identify --out writes it), the identification CSV (ident_csv_load: identify --csv) and the
 * disturbance CSV (dist_parse "csv:FILE": --disturbance). They take a path: the input is written
 * to a memfd read back through /proc/self/fd/N (no disk).
 *
 *   byte 0 mod 3: 0 model file, 1 identification CSV, 2 disturbance CSV; then the file's bytes.
 *
 * Checked (abort() on a violation): no crash, leak or UB; a refusal says "FILE:..." (the path
 * first) and leaves the outputs untouched; an accepted model has 1 <= na, nb <= 4, finite
 * coefficients, zeros past the order, |b1| > 1e-6 and no ts_s or a positive one (ident_model_load
 * accepts the same model or refuses on the rate alone); an accepted CSV has at least one sample, only finite values and no more samples than
 * lines (one value per line: a line is never read as two).
 */
#define _GNU_SOURCE /* memfd_create */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "sim/disturbance.h"
#include "sim/identify.h"

#define FUZZ_CHECK(cond, ...)                                                  \
    do {                                                                       \
        if (!(cond)) {                                                         \
            fprintf(stderr, "fuzz_sim_files: invariant failed: %s: ", #cond);  \
            fprintf(stderr, __VA_ARGS__);                                      \
            fprintf(stderr, "\n");                                             \
            abort();                                                           \
        }                                                                      \
    } while (0)

static int g_fd = -1;
static char g_path[64];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    g_fd = memfd_create("fuzz_sim_files", 0);
    if (g_fd < 0) {
        perror("memfd_create");
        abort();
    }
    snprintf(g_path, sizeof g_path, "/proc/self/fd/%d", g_fd);
    return 0;
}

static void check_err(const char *err)
{
    const size_t n = strlen(g_path);
    FUZZ_CHECK(strncmp(err, g_path, n) == 0 && (err[n] == ':'), "refusal does not name the file: '%s'", err);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) {
        return 0;
    }
    const int which = data[0] % 3;
    const uint8_t *text = data + 1;
    const size_t len = size - 1;
    if (ftruncate(g_fd, 0) != 0 || pwrite(g_fd, text, len, 0) != (ssize_t)len) {
        abort();
    }
    size_t lines = 0; /* non-empty lines: newlines, and a last line without one */
    for (size_t i = 0; i < len; ++i) {
        lines += text[i] == '\n';
    }
    lines += len > 0 && text[len - 1] != '\n';
    char err[512];
    err[0] = '\0';
    if (which == 0) {
        /* A sentinel no file can produce (na 7), compared byte for byte on a refusal. */
        sim_model_t m;
        memset(&m, 0x5A, sizeof m);
        m.na = 7;
        m.nb = -3;
        const sim_model_t before = m;
        double ts = -2.0;
        const int rc = ident_model_load_ts(g_path, &m, &ts, err, sizeof err);
        if (rc == 0) {
            FUZZ_CHECK(m.na >= 1 && m.na <= SIM_ARX_ORDER_MAX && m.nb >= 1 && m.nb <= SIM_ARX_ORDER_MAX,
                       "order %d,%d", (int)m.na, (int)m.nb);
            for (int i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
                FUZZ_CHECK(isfinite(m.a[i]) && isfinite(m.b[i]), "a%d %g b%d %g", i + 1, m.a[i], i + 1, m.b[i]);
                FUZZ_CHECK((i < m.na || m.a[i] == 0.0) && (i < m.nb || m.b[i] == 0.0), "coefficient %d past the order",
                           i + 1);
            }
            FUZZ_CHECK(fabs(m.b[0]) > 1e-6, "b1 %g", m.b[0]);
            FUZZ_CHECK(ts == 0.0 || (isfinite(ts) && ts > 0.0), "ts_s %g", ts);
            /* ident_model_load: the same file, plus the 100 Hz check, same model when accepted. */
            sim_model_t m2 = before;
            const int rc2 = ident_model_load(g_path, &m2, err, sizeof err);
            if (rc2 == 0) {
                FUZZ_CHECK(memcmp(&m, &m2, sizeof m) == 0, "ident_model_load disagrees");
            } else {
                FUZZ_CHECK(rc2 == -1 && memcmp(&m2, &before, sizeof m2) == 0 && ts != 0.0, "rc %d", rc2);
                check_err(err);
            }
        } else {
            FUZZ_CHECK(rc == -1 && memcmp(&m, &before, sizeof m) == 0 && ts == -2.0, "rc %d, model written", rc);
            check_err(err);
        }
    } else if (which == 1) {
        double sentinel = 0.0;
        double *u = &sentinel, *y = &sentinel;
        int32_t n = -7;
        const int rc = ident_csv_load(g_path, &u, &y, &n, err, sizeof err);
        if (rc == 0) {
            FUZZ_CHECK(n >= 1 && (size_t)n < lines /* and a header */ && u != NULL && y != NULL, "%d samples from %zu lines", (int)n,
                       lines);
            for (int32_t i = 0; i < n; ++i) {
                FUZZ_CHECK(isfinite(u[i]) && isfinite(y[i]), "sample %d: %g %g", (int)i, u[i], y[i]);
            }
            free(u);
            free(y);
        } else {
            FUZZ_CHECK(rc == -1 && u == &sentinel && y == &sentinel && n == -7, "rc %d, outputs written", rc);
            check_err(err);
        }
    } else {
        char spec[80];
        snprintf(spec, sizeof spec, "csv:%s", g_path);
        disturbance_t d = {DIST_NONE, 7, NULL, 0};
        const int rc = dist_parse(spec, 400, &d, err, sizeof err);
        if (rc == 0) {
            FUZZ_CHECK(d.kind == DIST_CSV && d.values != NULL && d.count >= 1 && d.count <= lines,
                       "%zu values from %zu lines", (size_t)d.count, lines);
            for (size_t i = 0; i < d.count; ++i) {
                FUZZ_CHECK(isfinite(d.values[i]), "value %zu: %g", i, d.values[i]);
            }
            FUZZ_CHECK(dist_at(&d, 0) == d.values[0] && isfinite(dist_at(&d, INT32_MAX)), "dist_at");
            dist_free(&d);
        } else {
            FUZZ_CHECK(rc == -1 && d.kind == DIST_NONE && d.values == NULL && d.period_n == 7, "rc %d, output written",
                       rc);
            check_err(err);
        }
    }
    return 0;
}
