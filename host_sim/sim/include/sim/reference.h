/* SPDX-License-Identifier: MIT */
/**
 * @file reference.h
 * @brief Reference trajectories r[k] for the simulations (sine and the paper's S-curve move),
 *        computed with the project's own sine so traces agree across targets.
 */
#ifndef SIM_REFERENCE_H
#define SIM_REFERENCE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { REF_SINE = 0, REF_SCURVE = 1, REF_CONST = 2 } ref_kind_t;

typedef struct {
    ref_kind_t kind;
    double amp_mm;     /**< sine amplitude */
    double freq_hz;    /**< sine frequency */
    double dist_mm;    /**< S-curve travel (also the constant value for REF_CONST) */
    double t0_s;       /**< S-curve start */
    double tmove_s;    /**< S-curve duration */
} ref_spec_t;

/**
 * Parse "sine:AMP_MM:FREQ_HZ", "scurve:DIST_MM:T0_S:TMOVE_S" or "const:POS_MM". Returns 0, or -1
 * with a message in err (spec untouched).
 */
int ref_parse(const char *text, ref_spec_t *spec, char *err, size_t err_len);

/** r at sample k of period ts_s (mm). sine: AMP sin(2 pi f ts k);
 *  scurve: 0 until t0, DIST/2 (1 - cos(pi (t - t0)/TMOVE)) during the move, DIST after. */
double ref_at(const ref_spec_t *spec, int32_t k, double ts_s);

/** Samples per period of a sine at ts_s, or 0 when 1/(f ts) is not an integer (to 1e-9). */
int32_t ref_period_samples(const ref_spec_t *spec, double ts_s);

#ifdef __cplusplus
}
#endif

#endif /* SIM_REFERENCE_H */
