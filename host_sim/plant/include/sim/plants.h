/* SPDX-License-Identifier: MIT */
/**
 * @file plants.h
 * @brief Plant selection by name (--plant), for servo_sim and the host HAL.
 */
#ifndef SIM_PLANTS_H
#define SIM_PLANTS_H

#include "sim/plant.h"
#include "sim/plant_pmslm.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Open the plant called name ("paper" or "pmslm") with its default constants, at rest at 0 mm.
 * Each name has one static instance: opening it again resets it. Returns 0, or -1 for an
 * unknown name (out untouched).
 */
int sim_plant_open(const char *name, plant_t *out);

/**
 * Constants for later opens of "pmslm" (copied; NULL restores pmslm_params_default). For tests
 * and studies that vary the axis (encoder noise, friction) while running it by name.
 */
void sim_plant_pmslm_params(const pmslm_params_t *p);

/** Comma-separated list of the names sim_plant_open accepts, for help and error messages. */
const char *sim_plant_names(void);

#ifdef __cplusplus
}
#endif

#endif /* SIM_PLANTS_H */
