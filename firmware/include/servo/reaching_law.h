/* SPDX-License-Identifier: MIT */
/**
 * @file reaching_law.h
 * @brief The novel reaching law (2) of Sun, Fan and Wang (2011):
 *        s[k+1] = (1 - rho) s[k] - eps s[k] / (|s[k]| + delta),
 *        0 < rho < 1, eps >= 0, delta >= 0; delta = 0 is Gao's exponential law (s/|s| = sgn s).
 */
#ifndef REACHING_LAW_H
#define REACHING_LAW_H

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Gains of the reaching law. */
typedef struct {
    float rho;   /**< exponential rate, 0 < rho < 1 */
    float eps;   /**< switching gain, eps >= 0, same unit as s */
    float delta; /**< boundary width, delta >= 0, same unit as s; 0 = exponential law */
} reaching_law_t;

/** SERVO_OK, or the reason the gains are not admissible. Any context. */
servo_err_t reaching_law_validate(const reaching_law_t *law);

/**
 * The nominal next value (1 - rho) s - eps s / (|s| + delta). With delta = 0 and s = 0 the
 * switching term is taken as 0 (sgn 0 = 0). Interrupt context: bounded, no side effects.
 */
float reaching_law_next(const reaching_law_t *law, float s);

#ifdef __cplusplus
}
#endif

#endif /* REACHING_LAW_H */
