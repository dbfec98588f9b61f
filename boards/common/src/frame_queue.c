/* SPDX-License-Identifier: MIT */
/*
 * The CAN frame FIFO of the board ports (frame_queue.h): a ring of FRAME_QUEUE_CAPACITY frames.
 * Background context only (the ports call it from hal_can_* and their pump functions).
 */
#include "board_common/frame_queue.h"

void frame_queue_reset(frame_queue_t *q)
{
    q->head = 0u;
    q->count = 0u;
}

bool frame_queue_push(frame_queue_t *q, const hal_can_frame_t *f)
{
    if (q->count >= FRAME_QUEUE_CAPACITY) {
        return false;
    }
    q->slot[(uint16_t)((q->head + q->count) % FRAME_QUEUE_CAPACITY)] = *f;
    q->count = (uint16_t)(q->count + 1u);
    return true;
}

bool frame_queue_pop(frame_queue_t *q, hal_can_frame_t *f)
{
    if (q->count == 0u) {
        return false;
    }
    *f = q->slot[q->head];
    q->head = (uint16_t)((q->head + 1u) % FRAME_QUEUE_CAPACITY);
    q->count = (uint16_t)(q->count - 1u);
    return true;
}

uint16_t frame_queue_count(const frame_queue_t *q)
{
    return q->count;
}

bool frame_queue_full(const frame_queue_t *q)
{
    return q->count >= FRAME_QUEUE_CAPACITY;
}
