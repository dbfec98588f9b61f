/* SPDX-License-Identifier: MIT */
/**
 * @file scenario.h
 * @brief Named runs: the paper's five simulated cases (section 5.1) and its experiments
 *        (section 5.2) on the identified plant.
 */
#ifndef SIM_SCENARIO_H
#define SIM_SCENARIO_H

#include "sim/sim_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A named scenario and the values the paper prints for it (NaN where it prints none). */
typedef struct {
    const char *name;
    const char *what;        /**< one-line description */
    sim_run_cfg_t cfg;
    double paper_al, paper_qsm, paper_mdr;
} sim_scenario_t;

/** Look a scenario up by name; NULL when unknown. */
const sim_scenario_t *sim_scenario_find(const char *name);

/** The i-th scenario (0-based) or NULL past the end, for listings. */
const sim_scenario_t *sim_scenario_at(int i);

#ifdef __cplusplus
}
#endif

#endif /* SIM_SCENARIO_H */
