/* SPDX-License-Identifier: MIT */
/**
 * @file plant.h
 * @brief Plant models the host simulation runs the firmware against. The model is chosen at
 *        run time (--plant), so this is a function-pointer table (the brief's one exception to
 *        link-time substitution).
 *
 * Timing contract, per control tick k (period ts_s):
 *   1. y = measure_mm()        what the encoder reads at the start of the interrupt
 *   2. the controller computes u[k]
 *   3. step(u[k], w[k])        advance the plant by one period with u[k] applied
 * Whatever extra delay a real axis has (amplifier, current loop) lives inside the model.
 */
#ifndef SIM_PLANT_H
#define SIM_PLANT_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct plant_ops {
    const char *name;
    /** Put the plant at rest at y0_mm with zero command. */
    void (*reset)(void *self, double y0_mm);
    /** Measured position (mm) as the controller sees it (quantised by the model's encoder). */
    double (*measure_mm)(void *self);
    /** True position (mm), for error statistics. */
    double (*position_mm)(const void *self);
    /** Advance one control period with command u (model units: the paper's u, or volts) and
     *  the disturbance input w (the paper's xi in mm; a force in N for a physical model). */
    void (*step)(void *self, double u, double w);
    /** Amplifier enable (no actuation while false). NULL: always enabled. */
    void (*set_enable)(void *self, bool on);
} plant_ops_t;

/** A plant instance: its operations, its state, and its control period. */
typedef struct {
    const plant_ops_t *ops;
    void *self;
    double ts_s;
} plant_t;

/** The paper's identified ARX(2,2) model of the PMSLM (section 5). */
typedef struct {
    double a1, a2, b1, b2;  /**< y[k+1] + a1 y[k] + a2 y[k-1] = b1 u[k] + b2 u[k-1] + xi[k] */
    double y, y_prev;       /**< y[k], y[k-1] (mm) */
    double u_prev;          /**< u[k-1] */
    bool enabled;
} plant_paper_t;

/** a1 = -0.8699, a2 = -0.1301, b1 = 0.5099, b2 = 0.1952, Ts = 0.01 s (section 5). */
#define PLANT_PAPER_A1 (-0.8699)
#define PLANT_PAPER_A2 (-0.1301)
#define PLANT_PAPER_B1 0.5099
#define PLANT_PAPER_B2 0.1952
#define PLANT_PAPER_TS_S 0.01

/** Bind p to m with the paper's coefficients, at rest at 0. */
void plant_paper_init(plant_t *p, plant_paper_t *m);

extern const plant_ops_t plant_paper_ops;

#ifdef __cplusplus
}
#endif

#endif /* SIM_PLANT_H */
