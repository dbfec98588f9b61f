/* SPDX-License-Identifier: MIT */
/**
 * @file identify.h
 * @brief Least-squares identification of the ARX(2,2) model
 *        y[k+1] + a1 y[k] + a2 y[k-1] = b1 u[k] + b2 u[k-1] + e[k]
 *        from logged u and y, the excitation signals to log them with, and the model parameter
 *        file that `servo_sim run --model FILE` reads.
 *
 * The fit is a QR factorisation built one row at a time with Givens rotations (4 x 4, plain C),
 * so the nearly collinear regressors y[k], y[k-1] of an integrating plant are not squared into
 * the normal equations' condition number.
 */
#ifndef SIM_IDENTIFY_H
#define SIM_IDENTIFY_H

#include <stddef.h>
#include <stdint.h>

#include "sim/sim_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Result of an ARX(2,2) fit. */
typedef struct {
    sim_model_t model;      /**< a1, a2, b1, b2 */
    int32_t rows;           /**< regression rows used (samples - 2) */
    double residual_rms_mm; /**< RMS of the one-step prediction error */
    double r2_increment;    /**< R^2 of the predicted increment y[k+1] - y[k] (1 = perfect) */
    double nrmse_increment; /**< RMS error / RMS of the increment about its mean */
    double std_err[4];      /**< standard errors of a1, a2, b1, b2 (white equation error) */
} ident_result_t;

/**
 * Fit the model to u[0..n-1], y[0..n-1] (mm). Returns 0, or -1 with the reason in err
 * (fewer than 8 samples, regressors not exciting: rank-deficient, or a non-finite value).
 */
int ident_arx22(const double *u, const double *y, int32_t n, ident_result_t *out, char *err,
                size_t err_len);

/** Excitation kinds for identification runs. */
typedef enum { IDENT_PRBS = 0, IDENT_CHIRP = 1 } ident_excite_t;

/**
 * Excitation sample k (V): PRBS (9-bit maximum-length LFSR, each bit held hold samples),
 * amplitude +-amp; or a linear chirp from f0 to f1 Hz over n samples at ts_s, amplitude amp.
 * The PRBS sequence is the same for the same seed.
 */
typedef struct {
    ident_excite_t kind;
    double amp_v;
    int32_t hold;         /**< PRBS: samples per bit */
    uint32_t lfsr;        /**< PRBS: register state (seed, nonzero) */
    int32_t left;         /**< PRBS: samples left in the current bit */
    double f0_hz, f1_hz;  /**< chirp band */
    int32_t n;            /**< chirp length */
    double ts_s;
} ident_excitation_t;

/** Set up an excitation; seed 0 is replaced by 1 (an LFSR must not start at 0). */
void ident_excitation_init(ident_excitation_t *x, ident_excite_t kind, double amp_v, int32_t hold,
                           uint32_t seed, int32_t n, double ts_s);

/** The next excitation value for sample k. */
double ident_excitation_next(ident_excitation_t *x, int32_t k);

/**
 * Log an open-loop excitation run of n samples on the plant called plant_name into u and y
 * (caller's arrays of n), with white noise of standard deviation noise_sd on the plant's
 * disturbance input (mm for "paper", N of load force for "pmslm"; seeded by seed). Returns 0,
 * or -1 for an unknown plant.
 */
int ident_log_plant(const char *plant_name, const ident_excitation_t *excitation, int32_t n,
                    double noise_sd, uint32_t seed, double *u, double *y);

/**
 * Read a parameter file: lines `key = value` with keys a1, a2, b1, b2 (all required, once
 * each) and optionally ts_s; '#' starts a comment; blank lines are allowed. Returns 0, or -1
 * with "FILE:LINE: reason" in err (model untouched).
 */
int ident_model_load(const char *path, sim_model_t *model, char *err, size_t err_len);

/** Write a parameter file ident_model_load reads. Returns 0, or -1 with the reason in err. */
int ident_model_save(const char *path, const ident_result_t *fit, const char *source,
                     char *err, size_t err_len);

/**
 * Read the columns named u and y (or y_mm) from a CSV file with a header line (other columns
 * are ignored; a servo_sim run trace qualifies). On success *u and *y are heap arrays of *n
 * values (free them). Returns -1 with "FILE:LINE: reason" in err on any malformed line.
 */
int ident_csv_load(const char *path, double **u, double **y, int32_t *n, char *err,
                   size_t err_len);

#ifdef __cplusplus
}
#endif

#endif /* SIM_IDENTIFY_H */
