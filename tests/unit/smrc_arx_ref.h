/* SPDX-License-Identifier: MIT */
/**
 * @file smrc_arx_ref.h
 * @brief Reference for the lockstep test: law (18) exactly as firmware/src/smrc_arx.c computed it
 *        before the restructured step (issue 9), with every helper it used copied (ring push and
 *        read, reaching law, target, tick bookkeeping) under smrc_arx_ref_ names, so a later
 *        change to the firmware cannot move the reference with it. Compiled with the firmware's
 *        strict flags and -ffp-contract=off. Test code only: not part of the firmware.
 */
#ifndef SMRC_ARX_REF_H
#define SMRC_ARX_REF_H

#include <stdint.h>

#include "servo/smrc_arx.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The ring as the reference used it (the generic delay line of that time). */
typedef struct {
    float *buf;
    int32_t capacity;
    int32_t width;
    int32_t length;
    int32_t head;
    int32_t count;
} smrc_arx_ref_ring_t;

/** The running state of the reference (the firmware's smrc_arx_t of that time). */
typedef struct {
    smrc_arx_config_t cfg;
    float inv_c2b1;
    float inv_b1;
    smrc_arx_ref_ring_t hist;
    int32_t fresh;
    float r_prev;
    float e;
    smrc_tick_t tick;
} smrc_arx_ref_t;

servo_err_t smrc_arx_ref_validate(const smrc_arx_config_t *cfg, int32_t max_period);
int32_t smrc_arx_ref_max_period(int32_t storage_floats);
servo_err_t smrc_arx_ref_init(smrc_arx_ref_t *st, const smrc_arx_config_t *cfg, float *storage,
                              int32_t storage_floats);
servo_err_t smrc_arx_ref_configure(smrc_arx_ref_t *st, const smrc_arx_config_t *cfg);
void smrc_arx_ref_reset(smrc_arx_ref_t *st);
void smrc_arx_ref_mark(smrc_arx_ref_t *st);
servo_err_t smrc_arx_ref_compute(smrc_arx_ref_t *st, float y, float r, float r_next, float *u_req);
void smrc_arx_ref_record(smrc_arx_ref_t *st, float y, float r, float u_applied);
int32_t smrc_arx_ref_history(const smrc_arx_ref_t *st);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_ARX_REF_H */
