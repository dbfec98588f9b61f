/* SPDX-License-Identifier: MIT */
/**
 * @file identify.h
 * @brief Least-squares identification of ARX(na, nb) models, na, nb in 1..SIM_ARX_ORDER_MAX,
 *        y[k+1] + a1 y[k] + ... + a_na y[k+1-na] = b1 u[k] + ... + b_nb u[k+1-nb] + e[k]
 *        from logged u and y, the choice of the order by validation on held-out data, the
 *        excitation signals to log them with, and the model parameter file that
 *        `servo_sim run --model FILE` reads.
 *
 * The fit is a QR factorisation built one row at a time with Givens rotations (at most 8 x 8,
 * plain C), so the nearly collinear regressors y[k], y[k-1], ... of an integrating plant are not
 * squared into the normal equations' condition number.
 */
#ifndef SIM_IDENTIFY_H
#define SIM_IDENTIFY_H

#include <stddef.h>
#include <stdint.h>

#include "sim/sim_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Parameters of the largest model: a1..a4, b1..b4. */
#define IDENT_NP_MAX (2 * SIM_ARX_ORDER_MAX)

/** Result of an ARX(na, nb) fit. */
typedef struct {
    sim_model_t model;      /**< na, nb, a1..a_na, b1..b_nb (the rest 0) */
    int32_t rows;           /**< regression rows used (samples - max(na, nb)) */
    double residual_rms_mm; /**< RMS of the one-step prediction error */
    double r2_increment;    /**< R^2 of the predicted increment y[k+1] - y[k] (1 = perfect) */
    double nrmse_increment; /**< RMS error / RMS of the increment about its mean */
    /** Standard errors (white equation error) in the regressor's order: a1..a_na in
     *  [0, na), then b1..b_nb in [na, na + nb); the rest 0. For ARX(2,2): a1, a2, b1, b2. */
    double std_err[IDENT_NP_MAX];
} ident_result_t;

/**
 * Fit ARX(na, nb) to u[0..n-1], y[0..n-1] (mm): least squares over the rows
 * [-y[k], ..., -y[k+1-na], u[k], ..., u[k+1-nb]] -> y[k+1], k = max(na, nb) - 1 .. n - 2.
 * Returns 0, or -1 with the reason in err and *out untouched: na or nb outside
 * 1..SIM_ARX_ORDER_MAX, fewer than max(8, max(na, nb) + na + nb + 2) samples (at least one
 * row more than parameters), a non-finite value, or regressors not exciting (rank-deficient).
 */
int ident_arx(const double *u, const double *y, int32_t n, int32_t na, int32_t nb,
              ident_result_t *out, char *err, size_t err_len);

/**
 * ARX(na, nb) with an integrating pole: A(q) = (1 - q^-1) A'(q), A' of order na - 1 fitted by
 * ident_arx on the increments y[k] - y[k-1] (so A(1) = 0 exactly: a position axis integrates).
 * What closed-loop data needs (issue 18's excitation: u = -kp (y - y0) + dither): there the
 * feedback makes a leaky pole fit the loop as well as the integrator, and the unconstrained fit
 * drifts (measured on the pmslm axis: free-run NRMSE on an open-loop run 1.30 unconstrained, 0.011
 * integrating, the open-loop fit's own 0.008). na 2..SIM_ARX_ORDER_MAX, nb 1..SIM_ARX_ORDER_MAX;
 * out->std_err: a'1..a'_{na-1} in the a slots, 0 for the integrator (not estimated), then b as
 * usual; rows, residual and the increment figures are those of the increment fit (its residual
 * is the one-step error of y). Returns 0, or -1 with the
 * reason in err and *out untouched (the orders, too few samples, ident_arx's refusals, no memory).
 */
int ident_arx_integrating(const double *u, const double *y, int32_t n, int32_t na, int32_t nb,
                          ident_result_t *out, char *err, size_t err_len);

/** Most segments ident_arx_integrating_segments takes. */
#define IDENT_SEGMENTS_MAX 64

/** One contiguous stretch of logged samples (u[0..n-1], y[0..n-1]); stretches are separated by
 *  gaps of unknown length (a recorder's captures), so no regressor reads across two of them. */
typedef struct {
    const double *u;
    const double *y;
    int32_t n;
    /** Optional row weights (NULL: every row weight 1): w[k] >= 0 weighs the row whose target
     *  is y[k] (k = max(na, nb) .. n - 1; w[0..max(na, nb) - 1] are not read); 0 leaves the row
     *  out. */
    const double *w;
} ident_segment_t;

/**
 * ident_arx on several segments: one least-squares problem over the rows of every segment, each
 * segment's rows k = max(na, nb) - 1 .. n - 2 reading only its own samples (a segment shorter
 * than max(na, nb) + 1 gives no row). With one segment it is ident_arx, bit for bit (ident_arx
 * calls it). A segment's weights w (NULL: 1) scale its rows (the row and its target times
 * sqrt(w[k])); a row of weight 0 is left out, and the fit figures (rows, residual, the increment
 * figures, std_err) count the rows of weight > 0, unweighted: exact for 0 / 1 weights, which is
 * what ident_arx_integrating_trimmed gives. Returns 0, or -1 with the reason in err and *out
 * untouched: ident_arx's refusals, no segment, fewer rows than na + nb + 1 or fewer than 8
 * samples in all.
 */
int ident_arx_segments(const ident_segment_t *seg, int32_t nseg, int32_t na, int32_t nb,
                       ident_result_t *out, char *err, size_t err_len);

/**
 * ident_arx_integrating on several segments (1..IDENT_SEGMENTS_MAX): the increments are taken
 * inside each segment and fitted by ident_arx_segments, so neither an increment nor a regressor
 * spans a gap. With one segment it is ident_arx_integrating, bit for bit (which calls it). Each
 * segment needs 2 samples at least. Weights as ident_arx_segments: w[k] weighs the row whose
 * target is y[k] (the increment y[k] - y[k-1]).
 */
int ident_arx_integrating_segments(const ident_segment_t *seg, int32_t nseg, int32_t na,
                                   int32_t nb, ident_result_t *out, char *err, size_t err_len);

/** Residual multiple of the robust scale past which ident_arx_integrating_trimmed leaves a row out
 *  (Rousseeuw and Leroy's reweighted least squares: 2.5 sigma keeps 98.8 % of Gaussian rows). */
#define IDENT_TRIM_CUT_DEFAULT 2.5
/** Most refits of ident_arx_integrating_trimmed (it stops as soon as the kept rows repeat). */
#define IDENT_TRIM_ITER_MAX 30

/**
 * The rows of an integrating (or any) ARX model m whose one-step residual w[k] = y[k] - yhat[k]
 * (the row whose target is y[k], k = max(na, nb) .. n - 1 of each segment) is within limit_mm:
 * keep[] (one entry per sample, segment after segment, sum of seg[s].n) receives the segment's
 * own weight (seg[s].w[k], or 1) for those rows and 0 for the others; samples that are no row's
 * target keep their weight. Returns the number of rows kept (a row of weight 0 is not kept).
 */
int32_t ident_rows_within(const sim_model_t *m, const ident_segment_t *seg, int32_t nseg,
                          double limit_mm, double *keep);

/**
 * ident_arx_integrating_segments made robust to rows no linear model explains (an amplifier's
 * current limit under a large command step, a glitch): least squares, then again on the rows
 * whose residual is within cut x sigma, sigma = 1.4826 x the median |residual| of the last fit
 * over every row (the normal-consistent MAD scale, which the outliers barely move), until the
 * kept rows repeat (at most IDENT_TRIM_ITER_MAX fits). The segments' own weights stay (a row of
 * weight 0 is never taken back). More than half the rows are kept (cut >= 1 puts the median
 * inside). The first fit is over every row, or over the rows of weight > 0 in start[] (one entry
 * per sample, as keep: another order's keep, say) when start is not NULL: the iteration settles
 * on the fixed point nearest its start, not always the best, so a caller compares sigma over
 * starts. keep[] (sum of seg[s].n entries, may be NULL) receives the weights of the rows the
 * final fit was fitted on (so the segments with keep as their w refit the same model bit for
 * bit), *sigma_mm (may be NULL) the scale of its residual. With no outlier (every residual
 * within cut sigma) and no start it is the plain fit, bit for bit. Returns 0, or -1 with the
 * reason in err and *out untouched (ident_arx_integrating_segments's refusals, cut < 1, no
 * memory).
 */
int ident_arx_integrating_trimmed(const ident_segment_t *seg, int32_t nseg, int32_t na,
                                  int32_t nb, double cut, const double *start, double *keep,
                                  double *sigma_mm, ident_result_t *out, char *err,
                                  size_t err_len);

/** ident_arx(u, y, n, 2, 2, ...): the paper's model structure (results bit-identical). */
int ident_arx22(const double *u, const double *y, int32_t n, ident_result_t *out, char *err,
                size_t err_len);

/**
 * Validation by simulated output: run m in free simulation (its own past outputs, not the
 * measured ones: no one-step prediction) over [from, to), started from the measured y[k] and
 * u[k] for k <= from (so from >= max(na, nb) - 1, and every order starts at the same sample),
 * and return RMS(y - sim) / RMS(y - mean y) over [from, to).
 *
 * Position form. The simulation starts at the measured y[from], so comparing y - y[from] with
 * sim - y[from] is comparing y with sim: the start point's offset adds nothing (the model is not
 * started at 0). The model runs on the absolute y it was fitted on: an ARX model has no constant
 * term, and running it on y - y[from] would change it by A(1) y[from] unless sum a = -1
 * exactly. The increment form (simulating y[k+1] - y[k]) is not used: for an integrating axis
 * a wrong velocity gain, or a spurious pull toward y = 0 (A(1) != 0), shows as a drift of the
 * free-run position, which is exactly what validation must punish; the increment form would
 * hide both.
 *
 * Returns NAN for arguments it cannot use (from < max(na, nb) - 1, to - from < 2, an
 * invalid order, y constant over the segment), +INFINITY when the simulation diverges.
 */
double ident_sim_nrmse(const sim_model_t *m, const double *u, const double *y, int32_t from,
                       int32_t to);

/** Default share of the samples ident_arx_select fits on (the rest validates). */
#define IDENT_FIT_FRACTION_DEFAULT 0.7
/** Parsimony margin of ident_arx_select: relative NRMSE within which the lower order wins. */
#define IDENT_PARSIMONY_REL 0.02

/** One candidate order of ident_arx_select. */
typedef struct {
    int32_t na, nb;
    int32_t ok;    /**< 1: the fit on the fit segment succeeded (else nrmse is NAN) */
    double nrmse;  /**< validation NRMSE (ident_sim_nrmse on the held-out segment) */
    sim_model_t model; /**< the fit on the fit segment (when ok) */
} ident_candidate_t;

/** Result of ident_arx_select. */
typedef struct {
    int32_t count;                 /**< candidates tried, na-major: (1,1), (1,2), ... */
    ident_candidate_t cand[SIM_ARX_ORDER_MAX * SIM_ARX_ORDER_MAX];
    int32_t chosen;                /**< index of the chosen order in cand */
    int32_t fit_samples;           /**< samples [0, fit_samples) fitted; the rest validated */
    double validation_nrmse;       /**< the chosen order's NRMSE on the held-out segment */
    ident_result_t fit;            /**< the chosen order refit on ALL the samples */
} ident_select_t;

/**
 * Choose the order by validation: fit every (na, nb), 1 <= na <= na_max, 1 <= nb <= nb_max, on
 * the first floor(fit_fraction * n) samples (IDENT_FIT_FRACTION_DEFAULT: 0.7), compute each
 * one's ident_sim_nrmse on the rest, and choose by this rule (parsimony): among the candidates
 * whose NRMSE is within IDENT_PARSIMONY_REL (2 %) relative of the smallest, the one of the
 * lowest total order na + nb; a tie in na + nb goes to the smaller NRMSE, then the smaller na.
 * The chosen order is refit on all n samples (out->fit); out->validation_nrmse is that of the
 * held-out fit. Returns 0, or -1 with the reason in err and *out untouched: na_max or nb_max
 * outside 1..SIM_ARX_ORDER_MAX, fit_fraction outside (0, 1), fewer than 8 samples in either
 * segment, no candidate that could be fitted and validated, or the refit failing.
 */
int ident_arx_select(const double *u, const double *y, int32_t n, int32_t na_max, int32_t nb_max,
                     double fit_fraction, ident_select_t *out, char *err, size_t err_len);

/**
 * The zeros of the model: roots of B(z) = b1 z^{nb-1} + b2 z^{nb-2} + ... + b_nb (leading zero
 * coefficients lower the degree: those zeros are at infinity and not listed). re, im receive
 * up to SIM_ARX_ORDER_MAX - 1 roots: real roots with im = 0, a complex pair as two entries,
 * the one with im > 0 first. Closed form for degree 1 and 2 (the quadratic without
 * cancellation); for degree 3 the real root by bisection on the Cauchy bound, polished by Newton,
 * then the deflated quadratic in closed form (a real cubic has a real root; this keeps complex
 * roots exact conjugates). Returns the number of roots (0 when nb = 1 or B = b1 only), or -1 for
 * an invalid order.
 */
int ident_model_zeros(const sim_model_t *m, double re[], double im[]);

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

/** One line of f into buf (len >= 2), its newline and a CR before it dropped: 0, -1 at EOF, -2
 *  when the line does not fit (a NUL byte inside a line does not shorten it). The model, CSV and
 *  parameter-file readers share it. */
int ident_read_line(FILE *f, char *buf, size_t len);

/**
 * Read a parameter file: lines `key = value`: na and nb (integers 1..SIM_ARX_ORDER_MAX; both
 * optional, absent = 2, as in the files of the ARX(2,2)-only days), then exactly a1..a_na and
 * b1..b_nb (each once; b1 must satisfy |b1| > 1e-6: the laws divide by it), ts_s optional;
 * '#' starts a comment; blank lines are allowed. Returns 0, or -1 with "FILE:LINE: reason" or
 * "FILE: missing b3" in err (model untouched). Also refused: a ts_s other than the paper's
 * PLANT_PAPER_TS_S (the callers of this function run at that rate: use ident_model_load_ts to
 * read a file of another rate).
 */
int ident_model_load(const char *path, sim_model_t *model, char *err, size_t err_len);

/**
 * ident_model_load without the ts_s check: *ts_s (may be NULL) receives the file's ts_s, or 0
 * when the file has none. ts_s, when given, must be > 0.
 */
int ident_model_load_ts(const char *path, sim_model_t *model, double *ts_s, char *err,
                        size_t err_len);

/**
 * Write a parameter file ident_model_load reads: na, nb, a1..a_na, b1..b_nb, ts_s (the
 * sampling period the data were logged at: the plant's plant_t.ts_s; 0 or less writes no
 * ts_s, for data of unknown rate). Returns 0, or -1 with the reason in err.
 */
int ident_model_save(const char *path, const ident_result_t *fit, double ts_s,
                     const char *source, char *err, size_t err_len);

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
