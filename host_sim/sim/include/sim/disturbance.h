/* SPDX-License-Identifier: MIT */
/**
 * @file disturbance.h
 * @brief Disturbance sequences w[k] for the simulations: none, the paper's xi, or a CSV file
 *        (one value per line, repeated with its length as period).
 */
#ifndef SIM_DISTURBANCE_H
#define SIM_DISTURBANCE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { DIST_NONE = 0, DIST_PAPER = 1, DIST_CSV = 2, DIST_PAPER_REPEAT = 3 } dist_kind_t;

typedef struct {
    dist_kind_t kind;
    int32_t period_n;   /**< N of the paper's xi (400 in the paper) */
    double *values;     /**< CSV values (heap, host only) */
    size_t count;       /**< number of CSV values */
} disturbance_t;

/** The paper's xi exactly as printed (section 5.1):
 *  xi[k] = 2 sin(2 k pi / N) + 0.1 (-1)^(fix(k/20) + fix(k/400)) (0.7 sgn(mod(k,20) - 9.5) + 0.3).
 *  The 400 and 20 are the paper's literals (its N = 400); period_n scales only the sine. */
double dist_paper_xi(int32_t k, int32_t period_n);

/** The paper's xi with its square wave made N-periodic (the (-1)^fix(k/400) flip removed):
 *  what a repeating disturbance (cogging, friction along a periodic path) looks like. */
double dist_paper_xi_repeat(int32_t k, int32_t period_n);

/**
 * Parse a --disturbance spec: "none", "paper", "paper-repeat", or "csv:FILE". On error returns -1 and writes
 * a message naming the file, line and reason into err (size err_len); d is then untouched.
 */
int dist_parse(const char *spec, int32_t period_n, disturbance_t *d, char *err, size_t err_len);

/** w[k] for k >= 0. */
double dist_at(const disturbance_t *d, int32_t k);

/** Release the CSV values. */
void dist_free(disturbance_t *d);

#ifdef __cplusplus
}
#endif

#endif /* SIM_DISTURBANCE_H */
