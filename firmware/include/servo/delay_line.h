/* SPDX-License-Identifier: MIT */
/**
 * @file delay_line.h
 * @brief Ring buffer of fixed-width float samples: the period-N memory of the repetitive law.
 *
 * The storage is a caller-owned static array whose size is a compile-time constant; the
 * sample width (floats per sample) and the length (samples kept) are set at run time and
 * checked against it. Pushing never allocates and every access is O(width).
 */
#ifndef DELAY_LINE_H
#define DELAY_LINE_H

#include <stddef.h>
#include <stdint.h>

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A ring of `length` samples of `width` floats each, over caller storage. */
typedef struct {
    float *buf;             /**< caller's static storage */
    int32_t capacity;       /**< floats available in buf */
    int32_t width;          /**< floats per sample */
    int32_t length;         /**< samples kept (the longest delay that can be read) */
    int32_t head;           /**< index (in samples) where the next push goes */
    int32_t count;          /**< samples held, saturating at length */
} delay_line_t;

/**
 * Bind a ring to storage and set its shape; clears it (O(1), see delay_line_reset). Refused (dl
 * untouched) when width < 1, length < 1 or width * length > capacity_floats. Any context.
 */
servo_err_t delay_line_init(delay_line_t *dl, float *storage, int32_t capacity_floats,
                            int32_t width, int32_t length);

/**
 * Forget every sample (count = 0), O(1): the storage keeps its stale floats, but every read is
 * guarded by the count (delay_line_at), so none of them is ever seen. Any context.
 */
void delay_line_reset(delay_line_t *dl);

/** Append one sample of width floats, overwriting the oldest when full. Interrupt context. */
void delay_line_push(delay_line_t *dl, const float *sample);

/**
 * The store and head advance of delay_line_push2 without the count: the sample (a, b) goes into
 * slot head, head moves on (wrapping at length). Only for a caller that then keeps the count
 * itself, saturating at length (delay_line_push2 is this and that increment; the law (18) ring
 * folds it into its own counter, smrc_arx_record_inline). Width-2 rings only. Interrupt context;
 * inline: it sits on the control path.
 */
static inline void delay_line_put2(delay_line_t *dl, float a, float b)
{
    const int32_t offset = 2 * dl->head;
    float *dst = &dl->buf[offset];
    dst[0] = a;
    dst[1] = b;
    dl->head = (dl->head + 1 < dl->length) ? (dl->head + 1) : 0;
}

/**
 * delay_line_push for a ring of width 2, without the generic width loop: the sample (a, b).
 * Only for rings initialised with width 2 (the law (18) ring of (y, u)). Interrupt context;
 * inline: it sits on the control path.
 */
static inline void delay_line_push2(delay_line_t *dl, float a, float b)
{
    delay_line_put2(dl, a, b);
    if (dl->count < dl->length) {
        dl->count++;
    }
}

/**
 * Start dst (width 2, length >= 2) afresh from another ring of width 2: what delay_line_reset(dst)
 * then delay_line_push2 of src's samples of delays 2 and 1 (those src holds, n = min(count, 2))
 * leave, without the calls: the samples straight into slots 0 and 1, count n, head n (0 again on a
 * ring of 2 holding 2). Returns n. dst != src. Interrupt context, O(1) (the laws' seeds, on the
 * tick that switches the role: inline, as the straight copies they were).
 */
static inline int32_t delay_line_seed2(delay_line_t *dst, const delay_line_t *src)
{
    /* The slots of delays 1 and 2 in src, each one wrap back from its head (head < length). */
    const int32_t n = (src->count < 2) ? src->count : 2;
    const int32_t len = src->length;
    int32_t s1 = src->head - 1; /* delay 1 */
    if (s1 < 0) {
        s1 += len;
    }
    const float *b = src->buf;
    float *d = dst->buf;
    const int32_t o1 = 2 * s1; /* width 2 */
    if (n == 2) {
        int32_t s2 = s1 - 1; /* delay 2 */
        if (s2 < 0) {
            s2 += len;
        }
        const int32_t o2 = 2 * s2;
        d[0] = b[o2];
        d[1] = b[o2 + 1];
        d[2] = b[o1];
        d[3] = b[o1 + 1];
    } else if (n == 1) {
        d[0] = b[o1];
        d[1] = b[o1 + 1];
    } else {
        /* nothing recorded: an empty ring */
    }
    dst->head = (n < dst->length) ? n : 0;
    dst->count = n;
    return n;
}

/** Samples held (0..length). Interrupt context; inline: it sits on the control path. */
static inline int32_t delay_line_count(const delay_line_t *dl)
{
    return dl->count;
}

/**
 * The sample pushed `delay` pushes ago (1 = the latest), or NULL when 1 <= delay <= count
 * does not hold. Interrupt context; inline: the laws read four slots per tick.
 */
static inline const float *delay_line_at(const delay_line_t *dl, int32_t delay)
{
    if (delay < 1 || delay > dl->count) {
        return NULL;
    }
    int32_t idx = dl->head - delay;
    if (idx < 0) {
        idx += dl->length;
    }
    const int32_t offset = idx * dl->width;
    return &dl->buf[offset];
}

#ifdef __cplusplus
}
#endif

#endif /* DELAY_LINE_H */
