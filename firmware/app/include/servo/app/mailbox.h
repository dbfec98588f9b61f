/* SPDX-License-Identifier: MIT */
/**
 * @file mailbox.h
 * @brief Single-producer single-consumer ring of small messages between the background loop
 *        and the control interrupt (one ring per direction). Needs no lock: the producer writes the
 *        slot, then a barrier, then the head index; the consumer reads the head, the slot, then
 *        a barrier and the tail. Correct on one core where one side preempts the other.
 */
#ifndef SERVO_APP_MAILBOX_H
#define SERVO_APP_MAILBOX_H

#include <stdbool.h>
#include <stdint.h>

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Slots per ring (a power of two; one slot stays empty). */
#define MAILBOX_DEPTH 8

/** One message: an operation code and its arguments, or a result. */
typedef struct {
    uint16_t op;        /**< operation (the CAN command ID for commands) */
    uint16_t arg;       /**< small integer argument (mode, index) */
    float value;        /**< float argument */
    servo_err_t result; /**< result, for the interrupt-to-background ring */
    uint16_t arg2;      /**< second small integer argument (EXCITE: bit_ticks; arg: bits): a mode
                             command carries all it starts with in its one slot, taken whole */
} mailbox_msg_t;

/** A ring. Zero-initialise or mailbox_init before use. */
typedef struct {
    mailbox_msg_t slot[MAILBOX_DEPTH];
    volatile uint16_t head; /**< written by the producer only */
    volatile uint16_t tail; /**< written by the consumer only */
} mailbox_t;

/** Empty the ring (neither side may be using it). Any context. */
void mailbox_init(mailbox_t *mb);

/** Producer: append; false when full (nothing written). */
bool mailbox_post(mailbox_t *mb, const mailbox_msg_t *msg);

/** Consumer: take the oldest; false when empty. */
bool mailbox_take(mailbox_t *mb, mailbox_msg_t *out);

/** Messages waiting (either side). */
int32_t mailbox_count(const mailbox_t *mb);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_MAILBOX_H */
