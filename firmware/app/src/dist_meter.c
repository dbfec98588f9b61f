/* SPDX-License-Identifier: MIT */
#include "servo/app/dist_meter.h"

#include "servo/fmath.h"

void dist_meter_init(dist_meter_t *dm, int32_t window)
{
    dm->window = (window < 1) ? 1 : window;
    dm->lag = 0;
    dm->delta_mm = 0.0f;
    dm->mid_mm = 0.0f;
    dm->result_lag = 0;
    dm->result_valid = 0;
    dm->seq = 0u;
    dist_meter_restart(dm);
}

void dist_meter_set_window(dist_meter_t *dm, int32_t window)
{
    dm->window = (window < 1) ? 1 : window;
    dist_meter_restart(dm);
}

void dist_meter_restart(dist_meter_t *dm)
{
    dm->k = 0;
    dm->n_valid = 0;
    /* The first finite sample is below lo and above hi (or equal to them, the same float): it
     * becomes both. */
    dm->lo = FMATH_FLT_MAX;
    dm->hi = -FMATH_FLT_MAX;
}

int32_t dist_meter_update(dist_meter_t *dm, float d, int32_t lag)
{
    if (lag != 0 && lag != dm->lag) {
        dm->lag = lag;
        dist_meter_restart(dm);
    }
    if (lag != 0 && fmath_is_finite(d)) {
        if (d < dm->lo) {
            dm->lo = d;
        }
        if (d > dm->hi) {
            dm->hi = d;
        }
        dm->n_valid += 1;
    }
    dm->k += 1;
    if (dm->k < dm->window) {
        return 0;
    }
    int32_t published = 0;
    if (dm->n_valid > 0) {
        dm->delta_mm = 0.5f * (dm->hi - dm->lo);
        dm->mid_mm = 0.5f * (dm->hi + dm->lo);
        dm->result_lag = dm->lag;
        dm->result_valid = dm->n_valid;
        dm->seq += 1u;
        published = 1;
    }
    dist_meter_restart(dm);
    return published;
}
