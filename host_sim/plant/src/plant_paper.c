/* SPDX-License-Identifier: MIT */
/* The paper's identified PMSLM model: the plant of section 5.1's simulations. */
#include "sim/plant.h"

static void paper_reset(void *self, double y0_mm)
{
    plant_paper_t *m = self;
    m->y = y0_mm;
    m->y_prev = y0_mm;
    m->u_prev = 0.0;
}

static double paper_measure(void *self)
{
    const plant_paper_t *m = self;
    return m->y; /* the identified model has no encoder: y is what the paper fed back */
}

static double paper_position(const void *self)
{
    const plant_paper_t *m = self;
    return m->y;
}

static void paper_step(void *self, double u, double w)
{
    plant_paper_t *m = self;
    const double ua = m->enabled ? u : 0.0;
    const double y_next = -m->a1 * m->y - m->a2 * m->y_prev + m->b1 * ua + m->b2 * m->u_prev + w;
    m->y_prev = m->y;
    m->y = y_next;
    m->u_prev = ua;
}

static void paper_enable(void *self, bool on)
{
    plant_paper_t *m = self;
    m->enabled = on;
}

const plant_ops_t plant_paper_ops = {
    .name = "paper",
    .reset = paper_reset,
    .measure_mm = paper_measure,
    .position_mm = paper_position,
    .step = paper_step,
    .set_enable = paper_enable,
};

void plant_paper_init(plant_t *p, plant_paper_t *m)
{
    m->a1 = PLANT_PAPER_A1;
    m->a2 = PLANT_PAPER_A2;
    m->b1 = PLANT_PAPER_B1;
    m->b2 = PLANT_PAPER_B2;
    m->enabled = true;
    paper_reset(m, 0.0);
    p->ops = &plant_paper_ops;
    p->self = m;
    p->ts_s = PLANT_PAPER_TS_S;
}
