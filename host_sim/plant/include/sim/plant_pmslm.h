/* SPDX-License-Identifier: MIT */
/**
 * @file plant_pmslm.h
 * @brief A permanent-magnet synchronous linear motor axis as a servo engineer would model it:
 *        moving mass, force constant, viscous + Coulomb + Stribeck friction, cogging and force
 *        ripple periodic in position, an external load force; an ELMO-style amplifier (analog
 *        +-10 V command, velocity mode with an inner PI velocity loop or current mode, first-order
 *        current loop, current limit, enable); a 5 um incremental encoder with optional noise and
 *        glitches from a seeded PRNG of its own.
 *
 * Timing (plant.h's contract, the interrupt's latency inside the model): measure_mm() returns
 * the count latched at the tick's start; the command given to step() reaches the amplifier
 * latency_s later (ISR compute + DAC update); until then the previous command holds. The
 * mechanics and the amplifier's loops are integrated with RK4 at substeps per control period.
 *
 * Friction without chatter: the sign of v is regularised as v / sqrt(v^2 + v_reg^2), so below
 * v_reg the friction is a steep viscous "stick" (slope F_s / v_reg) rather than a switch; the
 * RK4 sub-step resolves that slope (m v_reg / F_s is several sub-steps). The Stribeck dip is
 * the rational form F_c + (F_s - F_c) / (1 + (v / v_s)^2). The step path uses only + - * /,
 * sqrt and the project's fmath_sin_turns: no libm transcendental, no heap, no OS call.
 */
#ifndef SIM_PLANT_PMSLM_H
#define SIM_PLANT_PMSLM_H

#include <stddef.h>
#include <stdint.h>

#include "sim/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Amplifier operating mode (ELMO "UM"): the analog command is a velocity or a current. */
typedef enum { PMSLM_AMP_VELOCITY = 0, PMSLM_AMP_CURRENT = 1 } pmslm_amp_mode_t;

/** Every physical constant of the axis, SI units (names carry them). */
typedef struct {
    /* Mechanics */
    double mass_kg;              /**< moving mass (forcer + carriage + scale head) */
    double kf_n_per_a;           /**< force constant */
    double visc_n_s_per_m;       /**< viscous friction */
    double coulomb_n;            /**< Coulomb (kinetic) friction */
    double static_n;             /**< breakaway friction, >= coulomb_n */
    double stribeck_m_s;         /**< Stribeck velocity */
    double v_reg_m_s;            /**< friction sign regularisation velocity */
    double pole_pitch_m;         /**< magnet pole pitch tau_p (N to S) */
    double cogging_n;            /**< cogging amplitude, period the slot pitch 2 tau_p / 3 */
    double cogging_phase_turns;  /**< cogging phase at x = 0 */
    double ripple_frac;          /**< force ripple, fraction of Kf i, period tau_p / 3 (6th el.) */
    /* Amplifier */
    int32_t mode;                /**< pmslm_amp_mode_t */
    double cmd_max_v;            /**< analog command clamp */
    double vel_scale_m_s_per_v;  /**< velocity mode: commanded velocity per volt */
    double cur_scale_a_per_v;    /**< current mode: commanded current per volt */
    double vel_kp_a_s_per_m;     /**< velocity loop proportional gain */
    double vel_ki_a_per_m_s;     /**< velocity loop integral gain (A per m/s per s) */
    double cur_tau_s;            /**< closed current loop time constant */
    double i_max_a;              /**< peak current limit */
    double latency_s;            /**< encoder latch to DAC update, 0 <= latency < ts */
    /* Encoder */
    double enc_res_m;            /**< count size */
    double enc_noise_counts;     /**< RMS noise added before quantisation (0: none) */
    double enc_glitch_prob;      /**< probability per read of a glitch (0: none) */
    double enc_glitch_counts;    /**< size of a glitch */
    uint64_t seed;               /**< PRNG seed (noise and glitches) */
    /* Integration */
    double ts_s;                 /**< control period */
    int32_t substeps;            /**< RK4 sub-steps per control period */
} pmslm_params_t;

/** The state of one axis (static allocation by the owner). */
typedef struct {
    pmslm_params_t p;
    double x_m, v_m_s, i_a;  /**< position, velocity, current */
    double z_m;              /**< velocity-loop integrator: integral of (v_cmd - v) */
    double u_hold_v;         /**< command applied until the latency has elapsed */
    double y_count_m;        /**< encoder reading latched at the start of the tick */
    uint64_t rng;
    int enabled;
} plant_pmslm_t;

/** The calibrated defaults (documented in the table in plant_pmslm.c and the README). */
void pmslm_params_default(pmslm_params_t *p);

/** "" when p is admissible, else the reason (static string). */
const char *pmslm_params_check(const pmslm_params_t *p);

/**
 * Set one constant from "NAME=VALUE" (NAME a field of pmslm_params_t, e.g. cogging_n=0 or
 * mode=1), then check the whole set. Returns 0, or -1 with the reason in err (p unchanged).
 */
int pmslm_params_set(pmslm_params_t *p, const char *assignment, char *err, size_t err_len);

/** Comma-separated names pmslm_params_set accepts, for help and error messages. */
const char *pmslm_params_names(void);

/** Bind plant to m with params p (copied), at rest at 0. Returns -1 when p is not admissible. */
int plant_pmslm_init(plant_t *plant, plant_pmslm_t *m, const pmslm_params_t *p);

/** Friction force (N) opposing motion at velocity v (m/s): Coulomb, Stribeck, viscous. */
double pmslm_friction_n(const pmslm_params_t *p, double v_m_s);

/** Cogging force (N) at position x (m). */
double pmslm_cogging_n(const pmslm_params_t *p, double x_m);

extern const plant_ops_t plant_pmslm_ops;

#ifdef __cplusplus
}
#endif

#endif /* SIM_PLANT_PMSLM_H */
