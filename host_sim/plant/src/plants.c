/* SPDX-License-Identifier: MIT */
#include "sim/plants.h"

#include <string.h>

#include "sim/plant_pmslm.h"

static plant_paper_t g_paper;
static plant_pmslm_t g_pmslm;
static pmslm_params_t g_pmslm_params;
static int g_pmslm_custom;

void sim_plant_pmslm_params(const pmslm_params_t *p)
{
    g_pmslm_custom = (p != NULL);
    if (p != NULL) {
        g_pmslm_params = *p;
    }
}

int sim_plant_open(const char *name, plant_t *out)
{
    if (name == NULL || out == NULL) {
        return -1;
    }
    if (strcmp(name, "paper") == 0) {
        plant_paper_init(out, &g_paper);
        return 0;
    }
    if (strcmp(name, "pmslm") == 0) {
        pmslm_params_t p;
        pmslm_params_default(&p);
        return plant_pmslm_init(out, &g_pmslm, g_pmslm_custom ? &g_pmslm_params : &p);
    }
    return -1;
}

const char *sim_plant_names(void)
{
    return "paper, pmslm";
}
