/* SPDX-License-Identifier: MIT */
/* ARX(2,2) least squares by Givens QR, excitation signals, model and CSV files. */
#include "sim/identify.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"
#include "sim/plant.h"
#include "sim/plants.h"

#define IDENT_NP 4
#define IDENT_LINE_MAX 1024

/* Rotate one row [phi, t] into the triangular factor R and the rotated right-hand side qt. */
static void ident_givens_add(double r[IDENT_NP][IDENT_NP], double qt[IDENT_NP],
                             const double phi[IDENT_NP], double t)
{
    double a[IDENT_NP + 1];
    memcpy(a, phi, sizeof(double) * IDENT_NP);
    a[IDENT_NP] = t;
    for (int j = 0; j < IDENT_NP; ++j) {
        if (a[j] == 0.0) {
            continue;
        }
        const double h = sqrt(r[j][j] * r[j][j] + a[j] * a[j]);
        const double c = r[j][j] / h;
        const double s = a[j] / h;
        r[j][j] = h;
        for (int l = j + 1; l < IDENT_NP; ++l) {
            const double rl = r[j][l];
            r[j][l] = c * rl + s * a[l];
            a[l] = -s * rl + c * a[l];
        }
        const double q = qt[j];
        qt[j] = c * q + s * a[IDENT_NP];
        a[IDENT_NP] = -s * q + c * a[IDENT_NP];
    }
}

static void ident_row(const double *u, const double *y, int32_t k, double phi[IDENT_NP])
{
    phi[0] = -y[k];
    phi[1] = -y[k - 1];
    phi[2] = u[k];
    phi[3] = u[k - 1];
}

int ident_arx22(const double *u, const double *y, int32_t n, ident_result_t *out, char *err,
                size_t err_len)
{
    if (n < 8) {
        snprintf(err, err_len, "%ld samples: need at least 8", (long)n);
        return -1;
    }
    for (int32_t k = 0; k < n; ++k) {
        if (!isfinite(u[k]) || !isfinite(y[k])) {
            snprintf(err, err_len, "sample %ld is not finite", (long)k);
            return -1;
        }
    }
    double r[IDENT_NP][IDENT_NP];
    double qt[IDENT_NP];
    memset(r, 0, sizeof r);
    memset(qt, 0, sizeof qt);
    for (int32_t k = 1; k + 1 < n; ++k) {
        double phi[IDENT_NP];
        ident_row(u, y, k, phi);
        ident_givens_add(r, qt, phi, y[k + 1]);
    }
    double rmax = 0.0;
    for (int j = 0; j < IDENT_NP; ++j) {
        rmax = (fabs(r[j][j]) > rmax) ? fabs(r[j][j]) : rmax;
    }
    double th[IDENT_NP];
    for (int j = IDENT_NP - 1; j >= 0; --j) {
        if (!(fabs(r[j][j]) > 1e-12 * rmax)) {
            snprintf(err, err_len, "the data do not excite the model (regressor %d is dependent "
                                   "on the others): use a richer excitation", j + 1);
            return -1;
        }
        double acc = qt[j];
        for (int l = j + 1; l < IDENT_NP; ++l) {
            acc -= r[j][l] * th[l];
        }
        th[j] = acc / r[j][j];
    }
    /* Fit quality on the increment, where an integrating plant's R^2 is not trivially 1. */
    const int32_t rows = n - 2;
    double se = 0.0, sd = 0.0, sd2 = 0.0;
    for (int32_t k = 1; k + 1 < n; ++k) {
        double phi[IDENT_NP];
        ident_row(u, y, k, phi);
        const double pred = th[0] * phi[0] + th[1] * phi[1] + th[2] * phi[2] + th[3] * phi[3];
        const double e = y[k + 1] - pred;
        const double d = y[k + 1] - y[k];
        se += e * e;
        sd += d;
        sd2 += d * d;
    }
    const double mean_d = sd / (double)rows;
    const double var_d = sd2 / (double)rows - mean_d * mean_d;
    ident_result_t res;
    res.model.a1 = th[0];
    res.model.a2 = th[1];
    res.model.b1 = th[2];
    res.model.b2 = th[3];
    res.rows = rows;
    res.residual_rms_mm = sqrt(se / (double)rows);
    res.r2_increment = (var_d > 0.0) ? 1.0 - (se / (double)rows) / var_d : NAN;
    res.nrmse_increment = (var_d > 0.0) ? res.residual_rms_mm / sqrt(var_d) : NAN;
    /* cov(theta) = sigma^2 (R^T R)^-1 = sigma^2 R^-1 R^-T: row norms of R^-1. */
    const double sigma = sqrt(se / (double)(rows > IDENT_NP ? rows - IDENT_NP : 1));
    for (int j = 0; j < IDENT_NP; ++j) {
        double col[IDENT_NP];
        for (int l = IDENT_NP - 1; l >= 0; --l) {
            double acc = (l == j) ? 1.0 : 0.0;
            for (int m = l + 1; m < IDENT_NP; ++m) {
                acc -= r[l][m] * col[m];
            }
            col[l] = acc / r[l][l];
        }
        /* col = R^-1 e_j; accumulate the squared row norms of R^-1 from its columns. */
        for (int l = 0; l < IDENT_NP; ++l) {
            res.std_err[l] = ((j == 0) ? 0.0 : res.std_err[l]) + col[l] * col[l];
        }
    }
    for (int l = 0; l < IDENT_NP; ++l) {
        res.std_err[l] = sigma * sqrt(res.std_err[l]);
    }
    *out = res;
    return 0;
}

void ident_excitation_init(ident_excitation_t *x, ident_excite_t kind, double amp_v, int32_t hold,
                           uint32_t seed, int32_t n, double ts_s)
{
    memset(x, 0, sizeof *x);
    x->kind = kind;
    x->amp_v = amp_v;
    x->hold = (hold > 0) ? hold : 1;
    x->lfsr = (seed & 0x1FFU) != 0U ? (seed & 0x1FFU) : 1U;
    x->left = 0;
    x->f0_hz = 0.2;
    x->f1_hz = 20.0;
    x->n = (n > 1) ? n : 2;
    x->ts_s = ts_s;
}

double ident_excitation_next(ident_excitation_t *x, int32_t k)
{
    if (x->kind == IDENT_CHIRP) {
        /* Phase of a linear sweep, in turns, evaluated with the project's sine. */
        const double t = (double)k * x->ts_s;
        const double dur = (double)x->n * x->ts_s;
        const double turns = x->f0_hz * t + 0.5 * (x->f1_hz - x->f0_hz) / dur * t * t;
        return x->amp_v * (double)fmath_sin_turns((float)(turns - floor(turns)));
    }
    if (x->left <= 0) {
        /* x^9 + x^5 + 1: period 511 bits. */
        const uint32_t bit = ((x->lfsr >> 8) ^ (x->lfsr >> 4)) & 1U;
        x->lfsr = ((x->lfsr << 1) | bit) & 0x1FFU;
        x->left = x->hold;
    }
    x->left -= 1;
    return ((x->lfsr & 1U) != 0U) ? x->amp_v : -x->amp_v;
}

int ident_log_plant(const char *plant_name, const ident_excitation_t *excitation, int32_t n,
                    double noise_sd, uint32_t seed, double *u, double *y)
{
    plant_t plant;
    if (sim_plant_open(plant_name, &plant) != 0) {
        return -1;
    }
    ident_excitation_t x = *excitation;
    uint64_t rng = (uint64_t)seed * 2654435761ULL + 0x9E3779B97F4A7C15ULL;
    /* Open loop: the velocity-mode axis integrates the command, so a zero-mean PRBS keeps
     * the travel a random walk of a few mm. */
    for (int32_t k = 0; k < n; ++k) {
        y[k] = plant.ops->measure_mm(plant.self);
        u[k] = ident_excitation_next(&x, k);
        double w = 0.0;
        if (noise_sd > 0.0) {
            /* Irwin-Hall: 12 uniforms from a 64-bit LCG, unit variance. */
            double acc = 0.0;
            for (int i = 0; i < 12; ++i) {
                rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
                acc += (double)(rng >> 11) * (1.0 / 9007199254740992.0);
            }
            w = noise_sd * (acc - 6.0);
        }
        plant.ops->step(plant.self, u[k], w);
    }
    return 0;
}

/* Strict number: the whole (trimmed) text must be one finite number. */
static int ident_number(const char *text, double *v)
{
    while (*text == ' ' || *text == '\t') {
        text++;
    }
    char *end = NULL;
    errno = 0;
    const double x = strtod(text, &end);
    if (end == text || errno != 0 || !isfinite(x)) {
        return -1;
    }
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') {
        end++;
    }
    if (*end != '\0') {
        return -1;
    }
    *v = x;
    return 0;
}

/* One line into buf; -1 at EOF, -2 when longer than the buffer. */
static int ident_getline(FILE *f, char *buf, size_t len)
{
    /* fgets writes a NUL at buf[len - 1] only when the line fills the buffer (strlen cannot tell:
     * the line may hold a NUL byte, and its rest would then read as another line). */
    buf[len - 1] = 'x';
    if (fgets(buf, (int)len, f) == NULL) {
        return -1;
    }
    if (buf[len - 1] == '\0' && buf[len - 2] != '\n') {
        const int c = fgetc(f);
        if (c != EOF) {
            return -2;
        }
    }
    buf[strcspn(buf, "\r\n")] = '\0';
    return 0;
}

static int ident_blank(const char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    return *s == '\0' || *s == '#';
}

int ident_model_load(const char *path, sim_model_t *model, char *err, size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    static const char *const keys[5] = {"a1", "a2", "b1", "b2", "ts_s"};
    double v[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    int seen[5] = {0, 0, 0, 0, 0};
    char line[IDENT_LINE_MAX];
    long lineno = 0;
    int rc = 0;
    int g;
    while (rc == 0 && (g = ident_getline(f, line, sizeof line)) != -1) {
        lineno++;
        if (g == -2) {
            snprintf(err, err_len, "%s:%ld: line longer than %d characters", path, lineno,
                     IDENT_LINE_MAX - 2);
            rc = -1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        if (ident_blank(line)) {
            continue;
        }
        char *eq = strchr(line, '=');
        if (eq == NULL) {
            snprintf(err, err_len, "%s:%ld: expected 'key = value', got '%s'", path, lineno, line);
            rc = -1;
            break;
        }
        *eq = '\0';
        char *key = line;
        while (*key == ' ' || *key == '\t') {
            key++;
        }
        size_t kl = strlen(key);
        while (kl > 0 && (key[kl - 1] == ' ' || key[kl - 1] == '\t')) {
            key[--kl] = '\0';
        }
        int idx = -1;
        for (int i = 0; i < 5; ++i) {
            if (strcmp(key, keys[i]) == 0) {
                idx = i;
            }
        }
        if (idx < 0) {
            snprintf(err, err_len, "%s:%ld: unknown key '%s' (want a1, a2, b1, b2, ts_s)", path,
                     lineno, key);
            rc = -1;
        } else if (seen[idx]) {
            snprintf(err, err_len, "%s:%ld: key '%s' given twice", path, lineno, key);
            rc = -1;
        } else if (ident_number(eq + 1, &v[idx]) != 0) {
            snprintf(err, err_len, "%s:%ld: value of '%s' is not a finite number: '%s'", path,
                     lineno, key, eq + 1);
            rc = -1;
        } else {
            seen[idx] = 1;
        }
    }
    fclose(f);
    if (rc != 0) {
        return -1;
    }
    for (int i = 0; i < 4; ++i) {
        if (!seen[i]) {
            snprintf(err, err_len, "%s:%ld: end of file: key '%s' is missing", path, lineno,
                     keys[i]);
            return -1;
        }
    }
    if (seen[4] && fabs(v[4] - PLANT_PAPER_TS_S) > 1e-9) {
        snprintf(err, err_len, "%s: ts_s = %g, but the simulation runs at %g s", path, v[4],
                 PLANT_PAPER_TS_S);
        return -1;
    }
    if (!(fabs(v[2]) > 1e-6)) {
        snprintf(err, err_len, "%s: b1 = %g: the law divides by b1", path, v[2]);
        return -1;
    }
    model->a1 = v[0];
    model->a2 = v[1];
    model->b1 = v[2];
    model->b2 = v[3];
    return 0;
}

int ident_model_save(const char *path, const ident_result_t *fit, const char *source,
                     char *err, size_t err_len)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot write: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# ARX(2,2): y[k+1] + a1 y[k] + a2 y[k-1] = b1 u[k] + b2 u[k-1]  (y mm, u V)\n");
    fprintf(f, "# identified by servo_sim identify from %s: %ld rows, residual RMS %.3g mm, "
               "R^2 of the increment %.6f\n",
            source, (long)fit->rows, fit->residual_rms_mm, fit->r2_increment);
    fprintf(f, "a1 = %.9g\na2 = %.9g\nb1 = %.9g\nb2 = %.9g\nts_s = %.9g\n", fit->model.a1,
            fit->model.a2, fit->model.b1, fit->model.b2, PLANT_PAPER_TS_S);
    if (fclose(f) != 0) {
        snprintf(err, err_len, "%s: write failed", path);
        return -1;
    }
    return 0;
}

/* Split line at commas in place; returns the field count (at most max). */
static int ident_split(char *line, char **fields, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (c == NULL) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    return n;
}

static char *ident_trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) {
        s[--n] = '\0';
    }
    return s;
}

#define IDENT_FIELDS_MAX 64

int ident_csv_load(const char *path, double **u_out, double **y_out, int32_t *n_out, char *err,
                   size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    char line[IDENT_LINE_MAX];
    char *fields[IDENT_FIELDS_MAX];
    long lineno = 0;
    int ncols = 0, iu = -1, iy = -1;
    int rc = 0;
    size_t cap = 4096, n = 0;
    double *u = malloc(cap * sizeof *u);
    double *y = malloc(cap * sizeof *y);
    int g;
    if (u == NULL || y == NULL) {
        snprintf(err, err_len, "%s: out of memory", path);
        rc = -1;
    }
    while (rc == 0 && (g = ident_getline(f, line, sizeof line)) != -1) {
        lineno++;
        if (g == -2) {
            snprintf(err, err_len, "%s:%ld: line longer than %d characters", path, lineno,
                     IDENT_LINE_MAX - 2);
            rc = -1;
            break;
        }
        if (ident_blank(line)) {
            continue;
        }
        const int nf = ident_split(line, fields, IDENT_FIELDS_MAX);
        if (ncols == 0) {
            for (int i = 0; i < nf; ++i) {
                const char *name = ident_trim(fields[i]);
                if (strcmp(name, "u") == 0 || strcmp(name, "u_v") == 0) {
                    iu = i;
                } else if (strcmp(name, "y") == 0 || strcmp(name, "y_mm") == 0) {
                    iy = i;
                }
            }
            if (iu < 0 || iy < 0) {
                snprintf(err, err_len, "%s:%ld: header needs columns 'u' and 'y' (or 'y_mm')",
                         path, lineno);
                rc = -1;
            }
            ncols = nf;
            continue;
        }
        if (nf != ncols) {
            snprintf(err, err_len, "%s:%ld: %d fields, the header has %d", path, lineno, nf,
                     ncols);
            rc = -1;
            break;
        }
        double uv, yv;
        if (ident_number(fields[iu], &uv) != 0) {
            snprintf(err, err_len, "%s:%ld: u is not a finite number: '%s'", path, lineno,
                     fields[iu]);
            rc = -1;
            break;
        }
        if (ident_number(fields[iy], &yv) != 0) {
            snprintf(err, err_len, "%s:%ld: y is not a finite number: '%s'", path, lineno,
                     fields[iy]);
            rc = -1;
            break;
        }
        if (n == cap) {
            cap *= 2;
            double *nu = realloc(u, cap * sizeof *nu);
            if (nu != NULL) {
                u = nu;
            }
            double *ny = realloc(y, cap * sizeof *ny);
            if (ny != NULL) {
                y = ny;
            }
            if (nu == NULL || ny == NULL || n >= (size_t)INT32_MAX - 1) {
                snprintf(err, err_len, "%s:%ld: out of memory", path, lineno);
                rc = -1;
                break;
            }
        }
        u[n] = uv;
        y[n] = yv;
        n++;
    }
    fclose(f);
    if (rc == 0 && ncols == 0) {
        snprintf(err, err_len, "%s:%ld: no header line", path, lineno);
        rc = -1;
    }
    if (rc == 0 && n < 8) {
        snprintf(err, err_len, "%s:%ld: %zu data lines: need at least 8", path, lineno, n);
        rc = -1;
    }
    if (rc != 0) {
        free(u);
        free(y);
        return -1;
    }
    *u_out = u;
    *y_out = y;
    *n_out = (int32_t)n;
    return 0;
}
