/* SPDX-License-Identifier: MIT */
/**
 * @file commission_fit.h
 * @brief Commissioning an axis (issue 18), the host side after the capture: the fit of a
 *        closed-loop capture (the drive's HOLD loop plus a PRBS dither), its validation on data
 *        not fitted, the physics checks, the design step on every candidate, the bounds and eps
 *        from the measured disturbance, and the drive's parameter set of a candidate. Host only
 *        (double), pure: no I/O but the JSON writer.
 *
 * Data. One or more contiguous segments of (u_v[k] applied command in V, y_mm[k] = encoder
 * counts x enc_mm_per_count) at the control rate; the recorder holds about 1365 records, so a
 * long excitation arrives as several segments with gaps of unknown length between them.
 *
 * Fit. Closed-loop data: every candidate ARX(na, nb), 2 <= na <= na_max, 1 <= nb <= nb_max, is
 * fitted with the integrator imposed (ident_arx_integrating_segments: A = (1 - q^-1) A', no
 * regressor or increment across a gap; the unconstrained fit of such data gives a leaky pole,
 * ident_arx_integrating's note). na = 1 would be the bare integrator with no dynamics: not a
 * candidate.
 *
 * Rows. A stiff hold (the drive's own sliding-mode HOLD, built from its default model, not the
 * axis's) amplifies the dither into command steps of 3..5 V, and a step that large drives the
 * amplifier's velocity loop into its current limit for a tick or two: rows no linear model
 * explains. Measured on the 6 kg carriage (its capture of 2 x 1365 samples): the offline model's
 * one-step residual there has an RMS of 111 um against a median of 16 um, its RMS grows from 36
 * um on the rows after a step below 1 V to 400 um after one above 4 V; least squares over every
 * row fits those steps as plant (ARX(2,2) gain 66 mm/s per V, Delta 0.60 mm, eps 0.077 mm:
 * tracking 16 / 3.1 um max / RMS against the offline model's 7.7 / 1.8). The same capture with
 * the current limit raised to 1000 A fits well (ARX(2,3) 6.9 / 1.8 um) and one with the
 * friction and cogging removed does not (13 / 3.7 um): the bias is the limit, not the
 * disturbance fed back through the loop, and a longer capture (--bits 4088) keeps it. So the rows
 * are classified first: the trimmed fit (ident_arx_integrating_trimmed: least squares, then
 * again on the rows within IDENT_TRIM_CUT_DEFAULT x the MAD scale of the residual, until the rows
 * repeat) of every candidate order, each started from every row and from the best rows found so
 * far, the one of the smallest scale winning (a fixed point of the iteration is not always the
 * best: ident_arx_integrating_trimmed's note); on the fitted data for the validation (the
 * held-out rows classified by that model at the same limit: they enter no fit), on all of it for
 * the refit and the bounds. Every candidate is then fitted (weighted rows, w = 0 left out),
 * validated and bounded on those rows alone: the law the model is for tracks smooth references,
 * where the limit is not reached. A capture with no such row (every residual within the limit)
 * keeps every row: the least-squares fits over all of it, as before. linear_samples and
 * trim_sigma_mm report it: 75 % of the 6 kg capture's rows are kept, 97 % of the default axis's.
 *
 * Validation. The fit runs without the held-out data: the last segment when there are several,
 * the last 25 % of a single one. The held-out data's simulated-output NRMSE is the candidate's
 * validation figure, in velocity form: the velocity model A'(q) dy = B(q) u (dy[k] = y[k] -
 * y[k-1] inside a segment) in free run on the measured command (ident_sim_nrmse's, every order
 * started at the same sample), restarted from the measured data after every row left out and
 * scored on the rows kept (a linear model cannot follow the limited steps, and through them every
 * order drifts alike). Not the position form ident_arx_select uses on open-loop runs:
 * on a held axis the position's free run integrates the unmodelled friction (stick-slip at low
 * speed) over the whole held-out segment, so it scores every order alike (measured on the
 * default pmslm axis, 4 x 1365 samples under a 0.5 V/mm hold: 0.546..0.582 for all twelve
 * orders, ARX(2,1) included, against 0.0125..0.066 in velocity form). The two faults the position
 * form is there to catch cannot hide here: a spurious pull toward y = 0 (A(1) != 0) is excluded
 * by the imposed integrator, and a wrong velocity gain is an error of the simulated velocity
 * itself. The candidate's model is then refit on all the data.
 *
 * Checks, in this order (the first that fails is the answer, status and reason):
 *  1. the capture holds at least COMMISSION_SAMPLES_MIN samples, the held-out part at least
 *     COMMISSION_VALIDATE_MIN: "capture too short" (COMMISSION_FIT_E_SHORT);
 *  2. the position range is at least COMMISSION_MOVE_COUNTS_MIN counts and the command changed:
 *     "the axis did not move: amplifier off or encoder frozen" (COMMISSION_FIT_E_NO_MOTION);
 *  3. the best validation NRMSE is at most opts.nrmse_max (COMMISSION_NRMSE_MAX_DEFAULT):
 *     "model fails validation (NRMSE x on held-out data)" (COMMISSION_FIT_E_VALIDATION);
 *  4. among the validated candidates, the static (velocity) gain B(1) / A'(1) has the expected
 *     sign: "encoder or motor direction reversed" (COMMISSION_FIT_E_DIRECTION);
 *  5. the design step (ident_order_verdict: smrc_pp_design at the default spec) and the drive's
 *     own checks (params_check, servo_derive_check at the rate) accept at least one of them: else
 *     the design's reason for the best validated one (COMMISSION_FIT_E_DESIGN).
 * A candidate is ADMISSIBLE when it passes 3, 4 and 5 and its verdict is clean, widened or slow
 * (nb = 1 has no sampling zero: ident_order.h). The admissible ones are listed in preference
 * order: the clean ones by ident_order's rule (ident_order_judge: within IDENT_ORDER_SPREAD of
 * the best clean NRMSE the lowest na + nb, then the smaller NRMSE), then the other clean ones by
 * NRMSE, then the widened / slow ones by NRMSE. The first is the chosen one.
 *
 * Bounds. The one-step residual w[k] = y[k+1] - yhat[k+1] of a candidate's model on all the data
 * (the rows kept: the limited steps are the excitation's, not the tracking's; on the 6 kg
 * carriage they made Delta 0.60 mm and eps 0.077 mm, which alone costs the offline model 30 %
 * of its max error) is the disturbance the law sees: the lag-L law's disturbance is w[k] - w[k-L]
 * (docs/control-law.md, "The bounds with a Q filter", the same for smrc_pp). So
 * Delta1 = max |w[k] - w[k-1]| (the SMC, lag 1) and Delta = max w - min w (the SMRC at a lag N
 * the tracking request fixes later: the range bounds every lag). eps = smc_bounds_tune_eps(rho,
 * delta, Delta): the eps of the smallest Delta_QSM for the tracking law. The drive's defaults are
 * the paper's experimental gains of section 5.2 (rho 0.8, eps 0.005, delta 0.01 mm) with an
 * assumed Delta = Delta1 = 0.2 mm (Delta_QSM 0.244 mm; the eps of the smallest band for that
 * Delta would be 0.0288, band 0.216). rho and delta stay at those defaults: nothing in the capture
 * measures them (rho is the reaching speed the experiments ran, delta the law's power term), and
 * smc_bounds_tune_eps takes them as given. eps and both Deltas follow the measurement (the
 * default pmslm axis under the drive's HOLD, its chosen ARX(2,3): Delta 0.016 mm, Delta1 0.013
 * mm, eps 0.0046 mm, band 0.017 mm).
 */
#ifndef SIM_COMMISSION_FIT_H
#define SIM_COMMISSION_FIT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "servo/app/params.h"
#include "sim/identify.h"
#include "sim/params_file.h"
#include "sim/sim_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Most segments of a capture. */
#define COMMISSION_SEGMENTS_MAX IDENT_SEGMENTS_MAX
/** Most candidates: na 2..4 x nb 1..4 (12; room for the table's 4 x 4). */
#define COMMISSION_CANDIDATES_MAX (SIM_ARX_ORDER_MAX * SIM_ARX_ORDER_MAX)
/** Most parameters of a candidate's set. */
#define COMMISSION_PARAMS_MAX 24

/**
 * Validation NRMSE above which a model is refused. A model that explains nothing scores about 1
 * (it predicts no motion: the error is the signal; noise-only data in tests/sim/
 * test_commission_fit.cpp), the unconstrained closed-loop fit that drifts away 1.30
 * (ident_arx_integrating's note). Adequate models score one to two orders below: the identify
 * tests' open-loop fits of the pmslm axes 0.005..0.036 (ARX(2,4) 0.0061, ARX(2,2) 0.036 on the
 * default axis), the closed-loop integrating fit 0.011 on an open-loop run, and here (velocity
 * form, closed loop) 0.0125..0.066 on the default axis, 0.032..0.27 on the 6 kg carriage, whose
 * structurally short ARX(2,2) scores 0.18 in the identify test and still tracks. 0.3 passes
 * that worst adequate model with a 1.7x margin and refuses anything within a factor 3 of the
 * no-information level.
 */
#define COMMISSION_NRMSE_MAX_DEFAULT 0.3
/** Fewest samples: 20 rows per parameter of the largest model (8) fitted, plus the held-out. */
#define COMMISSION_SAMPLES_MIN 200
/** Fewest held-out samples (0.5 s at 100 Hz: 25 bits of the 20 ms PRBS). */
#define COMMISSION_VALIDATE_MIN 50
/** Fewest encoder counts of position range for an axis that moved (a standing axis shows 1-2
 *  counts of quantisation flicker). */
#define COMMISSION_MOVE_COUNTS_MIN 4.0

/** One contiguous segment of the capture. */
typedef struct {
    const double *u_v;  /**< applied command, V */
    const double *y_mm; /**< position: counts x enc_mm_per_count */
    int32_t n;
} commission_segment_t;

/** The capture and what the drive says about it. */
typedef struct {
    double ts_s;             /**< control period of the capture (1 / the drive's rate, whole Hz) */
    double cmd_limit_v;      /**< the drive's command clamp (goes to the parameter set; 0: the
                                  drive's default) */
    double enc_mm_per_count; /**< encoder resolution (the moved check; the parameter set; 0: the
                                  drive's default, 5 um) */
    int32_t gain_sign;       /**< +1: a positive command moves the count up; -1 the reverse */
    int32_t nseg;            /**< segments, 1..COMMISSION_SEGMENTS_MAX */
    commission_segment_t seg[COMMISSION_SEGMENTS_MAX];
} commission_data_t;

/** The fit's own choices. */
typedef struct {
    int32_t na_max, nb_max; /**< largest orders tried (4, 4); na_max >= 2 */
    double nrmse_max;       /**< validation threshold (COMMISSION_NRMSE_MAX_DEFAULT) */
    double rho;             /**< reaching law rho (the drive's default 0.8) */
    double delta_mm;        /**< reaching law delta (the drive's default 0.01 mm) */
} commission_fit_opts_t;

/** Outcome of commission_fit. */
typedef enum {
    COMMISSION_FIT_OK = 0,
    COMMISSION_FIT_E_ARGS = 1,       /**< bad data or options (the reason says which) */
    COMMISSION_FIT_E_SHORT = 2,      /**< capture too short */
    COMMISSION_FIT_E_NO_MOTION = 3,  /**< the axis did not move */
    COMMISSION_FIT_E_VALIDATION = 4, /**< no model validates */
    COMMISSION_FIT_E_DIRECTION = 5,  /**< the gain has the wrong sign */
    COMMISSION_FIT_E_DESIGN = 6      /**< no candidate the design (and the drive) accepts */
} commission_fit_status_t;

/** One candidate order. */
typedef struct {
    int32_t na, nb;
    int32_t ok;              /**< 1: fitted (held-out and all data) and validated */
    double fit_nrmse;        /**< simulated-output NRMSE on the data it was fitted on */
    double val_nrmse;        /**< simulated-output NRMSE on the held-out data */
    double gain_mm_per_v_s;  /**< velocity gain B(1) / (A'(1) ts) of model (mm/s per V) */
    int32_t verdict;         /**< ident_design_verdict_t of model */
    int32_t reason;          /**< servo_err_t: the design's (REFUSED) or the drive's refusal */
    int32_t drive_ok;        /**< 1: the drive's params_check and servo_derive_check take set */
    int32_t admissible;      /**< 1: validated, right sign, accepted (see the file comment) */
    sim_model_t model;       /**< refit on all the data: the model that goes to the drive */
    double resid_rms_mm;     /**< RMS of the one-step residual w of model on all the data */
    double big_delta1_mm;    /**< max |w[k] - w[k-1]| */
    double big_delta_mm;     /**< max w - min w */
    double eps_mm;           /**< smc_bounds_tune_eps(rho, delta, big_delta) */
    double qsm_mm;           /**< its Delta_QSM (the tracking law's band) */
    double qsm1_mm;          /**< Delta_QSM of the SMC for big_delta1 at that eps */
    /** The drive's parameter set (drive_ok; else nparams = 0), in the order a host sends it:
     *  model_na, model_nb, a1..a4, b1..b4 (0 past the orders, rounded to float), law_form 0
     *  (auto), sliding_pole_hz 0 (the design's rule), q_filter 0 (the design chooses for
     *  smrc_pp), rho, delta_mm, eps_mm, big_delta_mm, big_delta1_mm, cmd_limit_v,
     *  enc_mm_per_count, ctrl_rate_hz: with them the drive runs the design `servo_sim run
     *  --model FILE` runs on model. */
    int32_t nparams;
    commission_param_t params[COMMISSION_PARAMS_MAX];
    servo_params_t set;      /**< the drive's defaults with params applied */
} commission_candidate_t;

/** Result of commission_fit. */
typedef struct {
    int32_t status;               /**< commission_fit_status_t */
    char reason[256];             /**< "" when COMMISSION_FIT_OK */
    double ts_s;                  /**< the capture's period */
    double nrmse_max, rho, delta_mm; /**< the options used */
    int32_t segments;             /**< segments given */
    int32_t samples;              /**< samples given */
    int32_t fit_samples;          /**< samples fitted for validation */
    int32_t val_samples;          /**< samples held out */
    double range_counts;          /**< position range over the capture, counts */
    int32_t linear_samples;       /**< samples whose row the linear model explains (the rows
                                       fitted and bounded: the file comment, "Rows") */
    double trim_sigma_mm;         /**< the robust scale of the largest candidate's residual
                                       (NAN: no trimming, every row used) */
    int32_t count;                /**< candidates, na-major: (2,1), (2,2), ... */
    commission_candidate_t cand[COMMISSION_CANDIDATES_MAX];
    int32_t chosen;               /**< index into cand, -1 when refused */
    int32_t nadmissible;          /**< admissible candidates */
    int32_t order[COMMISSION_CANDIDATES_MAX]; /**< their indices into cand, preference order */
    commission_candidate_t admissible[COMMISSION_CANDIDATES_MAX]; /**< copies, same order */
} commission_fit_t;

/** Defaults: orders (4, 4), COMMISSION_NRMSE_MAX_DEFAULT, rho and delta of the drive's defaults
 *  (params_defaults). */
void commission_fit_defaults(commission_fit_opts_t *opts);

/**
 * Fit, validate and judge a capture (see the file comment). Fills *out always (the candidates
 * tried, status, reason) and returns out->status: 0, or the commission_fit_status_t of the first
 * check that failed, its reason also in why (may be NULL).
 */
int commission_fit(const commission_data_t *data, const commission_fit_opts_t *opts,
                   commission_fit_t *out, char *why, size_t why_len);

/** Release what a commission_fit_t holds (nothing on the heap at present: a no-op that callers
 *  keep, so the result may grow one). */
void commission_fit_free(commission_fit_t *fit);

/** "ok", "short", "no-motion", "validation", "direction", "design", "args". */
const char *commission_status_name(int32_t status);

/**
 * The report as one JSON object (servo_sim's style: numbers %.9g, null for non-finite): status,
 * reason, the capture's figures, every candidate (na, nb, fit_nrmse, validation_nrmse, gain,
 * design verdict, admissible, residual, Delta1, Delta, eps), the chosen order, the admissible
 * ones in preference order and, when a choice was made, its model and parameter set ("params":
 * {name: value, ...}). No newline at the end.
 */
void commission_fit_json(FILE *f, const commission_fit_t *fit);

#ifdef __cplusplus
}
#endif

#endif /* SIM_COMMISSION_FIT_H */
