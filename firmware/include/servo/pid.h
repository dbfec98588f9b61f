/* SPDX-License-Identifier: MIT */
/**
 * @file pid.h
 * @brief Position PID in the series form of TI DCL's DCL_PID (set-point weight on the
 *        proportional path, derivative on the measurement through a first-order filter,
 *        integrator clamped while the output saturates), plus velocity and acceleration
 *        feed-forward from the reference: the baseline the sliding-mode laws are compared with.
 *
 *   v[k]   = Kr r[k] - y[k] - D[k]           D: filtered Kd (y[k] - y[k-1]) (DCL c1, c2)
 *   I[k]   = I[k-1] + Kp Ki (r[k] - y[k]) f  f = 0 while the last output was clamped
 *   u[k]   = sat( Kp v[k] + I[k] + Kv (r[k+1] - r[k]) + Ka (r[k+1] - 2 r[k] + r[k-1]) )
 *
 * Config / state split as DCL: a const config, a state, pid_init / pid_reset / pid_step, and
 * pid_configure to swap gains in at a safe point (the integrator is kept: no bump).
 */
#ifndef PID_H
#define PID_H

#include <stdint.h>

#include "servo/servo_err.h"

/** Gains and limits. Units: u per unit of y (e.g. V/mm), per sample. */
typedef struct {
    float kp;     /**< series gain, > 0 */
    float ki;     /**< integral gain per sample (I += Kp Ki e), >= 0 */
    float kd;     /**< derivative gain in samples, >= 0 */
    float kr;     /**< set-point weight of the proportional path, usually 1 */
    float c1;     /**< derivative filter: 2 / (Ts + 2 tau) times Ts (dimensionless: 1 = none) */
    float c2;     /**< derivative filter: (Ts - 2 tau) / (Ts + 2 tau), in (-1, 1]; 0 = none */
    float u_min;  /**< lower output limit */
    float u_max;  /**< upper output limit, > u_min */
    float kff_v;  /**< velocity feed-forward: u per (y per sample) of r[k+1] - r[k] */
    float kff_a;  /**< acceleration feed-forward: u per (y per sample^2) */
} pid_config_t;

/** Running state (static allocation by the owner). */
typedef struct {
    pid_config_t cfg;
    float i;        /**< integrator */
    float d2, d3;   /**< derivative filter memory (DCL's d2, d3) */
    float i_on;     /**< 1 when the last output was not clamped, else 0 (DCL's i14) */
    float r_prev;   /**< r[k-1] */
    int32_t primed; /**< 0 until the first step (then r[k-1] and the D path are defined) */
} pid_state_t;

/** SERVO_OK or why cfg is not admissible. Any context. */
servo_err_t pid_validate(const pid_config_t *cfg);

/** Validate and take cfg, clear the state. Refused: st untouched. Background context. */
servo_err_t pid_init(pid_state_t *st, const pid_config_t *cfg);

/** Swap in new gains at a safe point, keeping the integrator. Refused: st untouched. */
servo_err_t pid_configure(pid_state_t *st, const pid_config_t *cfg);

/** Clear the integrator, the filter and the reference memory. */
void pid_reset(pid_state_t *st);

/**
 * u[k] from r[k], r[k+1] and the measured y[k]. A non-finite input or result is refused
 * (SERVO_E_NOT_FINITE, nothing changes). Interrupt context, bounded.
 */
servo_err_t pid_step(pid_state_t *st, float r, float r_next, float y, float *u);

#endif /* PID_H */
