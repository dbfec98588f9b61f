/* SPDX-License-Identifier: MIT */
#include "sim/plants.h"

#include <string.h>

static plant_paper_t g_paper;

int sim_plant_open(const char *name, plant_t *out)
{
    if (name == NULL || out == NULL) {
        return -1;
    }
    if (strcmp(name, "paper") == 0) {
        plant_paper_init(out, &g_paper);
        return 0;
    }
    return -1;
}

const char *sim_plant_names(void)
{
    return "paper";
}
