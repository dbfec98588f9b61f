/* SPDX-License-Identifier: MIT */
/**
 * @file frame_queue.h
 * @brief A fixed-capacity FIFO of CAN frames: the software queue a port keeps in front of its
 *        controller's transmit objects and behind its receive FIFO, so hal_can_send and
 *        hal_can_receive keep the order frames were queued or received in. Background context
 *        only (every hal_can_* function is); no locking. Static storage, C28x-safe (16-bit
 *        indices, no 8-bit types). Not part of the HAL: firmware/ never sees this header.
 */
#ifndef BOARD_COMMON_FRAME_QUEUE_H
#define BOARD_COMMON_FRAME_QUEUE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Frames one queue holds: a burst of replies, or a burst received between two polls. */
#define FRAME_QUEUE_CAPACITY 16u

/** A FIFO of frames; zero-initialised (static storage) or frame_queue_reset is empty. */
typedef struct {
    hal_can_frame_t slot[FRAME_QUEUE_CAPACITY];
    uint16_t head;  /**< index of the oldest frame */
    uint16_t count; /**< frames held, 0..FRAME_QUEUE_CAPACITY */
} frame_queue_t;

/** Empty the queue. Background context. */
void frame_queue_reset(frame_queue_t *q);

/** Append a copy of *f; false, and the queue unchanged, when it is full. Background context. */
bool frame_queue_push(frame_queue_t *q, const hal_can_frame_t *f);

/** Take the oldest frame into *f; false, and *f untouched, when empty. Background context. */
bool frame_queue_pop(frame_queue_t *q, hal_can_frame_t *f);

/** Frames held. Background context. */
uint16_t frame_queue_count(const frame_queue_t *q);

/** True when frame_queue_push would refuse. Background context. */
bool frame_queue_full(const frame_queue_t *q);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_COMMON_FRAME_QUEUE_H */
