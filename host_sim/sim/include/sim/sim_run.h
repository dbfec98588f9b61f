/* SPDX-License-Identifier: MIT */
/**
 * @file sim_run.h
 * @brief One closed-loop simulation: a plant, a reference, a disturbance and a control law from
 *        the firmware core, with per-window statistics (window = N samples) and a CSV trace.
 */
#ifndef SIM_RUN_H
#define SIM_RUN_H

#include <stdint.h>
#include <stdio.h>

#include "servo/smrc_pp_design.h"
#include "sim/reference.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Control laws the run can use. Every law runs the firmware's own code. */
typedef enum {
    SIM_LAW_SMRC = 0, /**< law (18): smrc_arx with lag N */
    SIM_LAW_SMC = 1,  /**< law (16) on the error model: smrc_arx with N = 1 */
    SIM_LAW_PID = 2,  /**< baseline: servo/pid.h, series PID + velocity/acceleration feed-forward */
    SIM_LAW_COUNT
} sim_law_t;

/** Largest ARX orders na, nb the host identifies and the laws accept. */
#define SIM_ARX_ORDER_MAX 4
/** ARX(na, nb) model: y[k+1] + a1 y[k] + ... + a_na y[k+1-na] = b1 u[k] + ... + b_nb u[k+1-nb].
 *  a[i] is a_{i+1}, b[j] is b_{j+1}; entries past na / nb are 0. */
typedef struct {
    int32_t na;                  /**< 1..SIM_ARX_ORDER_MAX */
    int32_t nb;                  /**< 1..SIM_ARX_ORDER_MAX */
    double a[SIM_ARX_ORDER_MAX];
    double b[SIM_ARX_ORDER_MAX];
} sim_model_t;

/** PID baseline gains (u per mm, per sample); the feed-forward comes from the run's model. */
typedef struct {
    double kp, ki, kd;  /**< series gain, integral per sample, derivative in samples */
    double d_tau_s;     /**< derivative filter time constant */
    int feed_forward;   /**< 1: velocity + acceleration feed-forward (inverse of the model) */
} sim_pid_t;

/** Everything that defines a run. */
typedef struct {
    const char *name;       /**< scenario name, "custom" for explicit options */
    const char *plant;      /**< plant name for sim_plant_open */
    sim_law_t law;
    double rho, eps, delta; /**< reaching law (2) */
    double dstar;           /**< d* */
    double big_delta;       /**< Delta assumed for the bounds (reported, not used by the law) */
    double c1, c2;          /**< sliding vector on [e[k-1], e[k]] */
    int32_t n_period;       /**< N: the law's period (SMRC, whole part) and the statistics window */
    double n_frac;          /**< fractional part of the law's period N + n_frac, [0, 1) */
    int32_t q_filter;       /**< smrc_q_t on the SMRC's period memory (0 = off: the paper's law) */
    int32_t interp;         /**< smrc_interp_t of a fractional period (default cubic) */
    int32_t periods;        /**< windows to simulate */
    ref_spec_t ref;
    const char *dist_spec;  /**< none | paper | csv:FILE */
    double u_max;           /**< command clamp |u| <= u_max (model units) */
    sim_model_t model;      /**< model for the law (default: the paper's identified model) */
    double model_ts_s;      /**< the model's sampling period (0: not stated); must be the plant's */
    double y0_offset_mm;    /**< initial position minus r[0] (0: start on the reference) */
    sim_pid_t pid;          /**< gains of SIM_LAW_PID */
    int32_t pid_tuned;      /**< 1: SIM_LAW_PID's gains and feed-forward from pid_tune on model */
    int32_t form;           /**< sim_form_t of SMC / SMRC */
    double pole_hz;         /**< smrc_pp's dominant sliding pole (0: the design's auto rule) */
    double cancel_radius;   /**< smrc_pp: zeros of B inside this are cancelled (< 0: the default) */
} sim_run_cfg_t;

/** Which form of the sliding-mode law a run uses. */
typedef enum {
    SIM_FORM_AUTO = 0, /**< the design step decides: (18) where it cancels a well-damped zero of
                            an ARX(2,2) model, smrc_pp elsewhere */
    SIM_FORM_18 = 1,   /**< law (18)/(16) as the paper (smrc_arx), whatever the model */
    SIM_FORM_PP = 2    /**< smrc_pp with the design step's surfaces */
} sim_form_t;

/** Per-window results (arrays of `windows` entries, heap, host only). */
typedef struct {
    int32_t windows;
    double *max_abs_s;
    double *max_abs_e_mm;
    double *rms_e_mm;
    double max_abs_u;       /**< peak applied command */
    int32_t first_smrc_k;   /**< first tick the law ran with lag N (-1: never) */
    int32_t samples;
    double *e_mm;           /**< per sample: true position - r (mm) */
    double *y_mm;           /**< per sample: measured position (mm) */
    double *u;              /**< per sample: applied command */
    int32_t form_used;      /**< SIM_FORM_18 or SIM_FORM_PP (the sliding-mode laws) */
    double pole_hz_used;    /**< smrc_pp: the sliding pole the design took */
    int32_t q_used;         /**< the Q filter the law ran with */
} sim_run_result_t;

/** Steady-state figures of a run, from window from_window on. */
typedef struct {
    double max_abs_e_mm;  /**< largest |e| */
    double rms_e_mm;      /**< RMS of e over all steady samples */
    double acf_lag_n;     /**< normalised autocorrelation of e at lag N (1: e repeats exactly) */
    double max_abs_u;     /**< peak |u| over the whole run */
} sim_steady_t;

/** Steady-state figures of r (lag n_period). Windows before from_window are skipped. */
sim_steady_t sim_steady(const sim_run_result_t *r, int32_t n_period, int32_t from_window);

/** sum e[k] e[k-lag] / sqrt(sum e[k]^2 sum e[k-lag]^2) over k in [from + lag, count). */
double sim_acf(const double *e, int32_t count, int32_t from, int32_t lag);

/**
 * Set cfg's law for a controller name: "smc", "smrc" (the novel law with cfg's delta),
 * "smc-exp", "smrc-exp" (Gao's exponential law: delta = 0), "pid". Returns -1 when unknown.
 */
int sim_controller_apply(const char *name, sim_run_cfg_t *cfg);

/** PID gains tuned for the pmslm axis in velocity mode (with feed-forward). */
sim_pid_t sim_pid_pmslm(void);

/** The paper's identified model (section 5). */
sim_model_t sim_model_paper(void);

/** The model in the core's form (float, the design step's and smrc_pp's convention). */
void sim_model_to_pp(const sim_model_t *m, smrc_pp_model_t *out);

/** Fill cfg with defaults: paper plant and model, SMRC, paper case-3 gains, N = 400, 8 periods,
 *  r = 20 sin(2 pi 0.25 t), the paper's xi, no clamp in practice (u_max = 1e6). */
void sim_run_defaults(sim_run_cfg_t *cfg);

/** "smrc", "smc", "pid". */
const char *sim_law_name(sim_law_t law);
/** Parse a law name; -1 when unknown. */
int sim_law_parse(const char *name, sim_law_t *law);

/**
 * Run cfg. csv (may be NULL) receives the trace with the header k,t_s,r_mm,y_mm,e_mm,s,u,lag,w.
 * Returns 0, or -1 with a message in err (res untouched: nothing to free).
 */
int sim_run(const sim_run_cfg_t *cfg, FILE *csv, sim_run_result_t *res, char *err,
            size_t err_len);

/** Release the result arrays. */
void sim_run_free(sim_run_result_t *res);

/** Largest value of a[from..count-1] (0 when empty). */
double sim_max_from(const double *a, int32_t count, int32_t from);

#ifdef __cplusplus
}
#endif

#endif /* SIM_RUN_H */
