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
