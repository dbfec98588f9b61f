/* SPDX-License-Identifier: MIT */
#include "servo/app/band_monitor.h"

void band_monitor_init(band_monitor_t *bm, int32_t m)
{
    bm->m = (m < 1) ? 1 : m;
    bm->events = 0u;
    band_monitor_reset(bm);
}

void band_monitor_reset(band_monitor_t *bm)
{
    bm->over = 0;
    bm->flag = false;
}

bool band_monitor_update(band_monitor_t *bm, float abs_s, float band)
{
    /* A NaN |s| counts as outside: never report "inside the band" for it. */
    if (!(abs_s <= band)) {
        if (bm->over < bm->m) {
            bm->over += 1;
        }
        if (bm->over >= bm->m && !bm->flag) {
            bm->flag = true;
            bm->events += 1u;
        }
    } else {
        bm->over = 0;
        bm->flag = false;
    }
    return bm->flag;
}
