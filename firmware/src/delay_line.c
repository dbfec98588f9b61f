/* SPDX-License-Identifier: MIT */
#include "servo/delay_line.h"

#include <stddef.h>

servo_err_t delay_line_init(delay_line_t *dl, float *storage, int32_t capacity_floats,
                            int32_t width, int32_t length)
{
    if (dl == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    if (width < 1 || length < 1 || capacity_floats < 1) {
        return SERVO_E_RANGE;
    }
    /* Division instead of width * length: the product could overflow int32_t. */
    if (length > capacity_floats / width) {
        return SERVO_E_CAPACITY;
    }
    dl->buf = storage;
    dl->capacity = capacity_floats;
    dl->width = width;
    dl->length = length;
    delay_line_reset(dl);
    return SERVO_OK;
}

void delay_line_reset(delay_line_t *dl)
{
    dl->head = 0;
    dl->count = 0;
}

void delay_line_push(delay_line_t *dl, const float *sample)
{
    const int32_t offset = dl->head * dl->width;
    float *dst = &dl->buf[offset];
    for (int32_t i = 0; i < dl->width; ++i) {
        dst[i] = sample[i];
    }
    dl->head = (dl->head + 1 < dl->length) ? (dl->head + 1) : 0;
    if (dl->count < dl->length) {
        dl->count++;
    }
}

int32_t delay_line_seed2(delay_line_t *dst, const delay_line_t *src)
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
