/* SPDX-License-Identifier: MIT */
/**
 * @file mailbox.h
 * @brief Request ring between the background loop (the producer) and the control interrupt (the
 *        consumer), answered in place: the consumer reads the oldest request in its slot, writes
 *        its result there and hands the slot back; the producer reads the answers back in order,
 *        which frees the slots. One ring, no second copy of a message either way (issue 19: the
 *        command path of the interrupt). Needs no lock: each index has one writer (head and read
 *        the producer, tail the consumer), and each side writes a slot, then a barrier, then its
 *        index, and reads an index, then a barrier, then the slot. Slots from read to tail are
 *        answered, from tail to head waiting; the producer writes none of them until read passes
 *        it. Correct on one core where one side preempts the other.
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

/** One message: an operation code, its arguments and, once answered, its result. */
typedef struct {
    uint16_t op;        /**< operation (the CAN command ID for commands) */
    uint16_t arg;       /**< small integer argument (mode, index) */
    float value;        /**< float argument */
    servo_err_t result; /**< the answer (mailbox_answer) */
    uint16_t arg2;      /**< second small integer argument (EXCITE: bit_ticks; arg: bits): a mode
                             command carries all it starts with in its one slot, taken whole */
} mailbox_msg_t;

/** A ring. Zero-initialise or mailbox_init before use. */
typedef struct {
    mailbox_msg_t slot[MAILBOX_DEPTH];
    /* Indices below MAILBOX_DEPTH, 32-bit: one aligned word each, written whole (also on C28x) */
    volatile uint32_t head; /**< next slot to post: written by the producer only */
    volatile uint32_t tail; /**< next request to answer: written by the consumer only */
    volatile uint32_t read; /**< next answer to read back: written by the producer only */
} mailbox_t;

/** Empty the ring (neither side may be using it). Any context. */
void mailbox_init(mailbox_t *mb);

/** Producer: append a request; false when full (MAILBOX_DEPTH - 1 posted and not read back,
 *  waiting or answered: nothing written). */
bool mailbox_post(mailbox_t *mb, const mailbox_msg_t *msg);

/** Consumer: the oldest waiting request, in its slot, for a consumer that has seen one waiting
 *  (mailbox_count > 0: its read of the head comes first). It stays the consumer's, unchanged by
 *  the producer, until mailbox_answer hands it back. */
mailbox_msg_t *mailbox_oldest(mailbox_t *mb);

/** Consumer: answer m, the request mailbox_oldest gave (the oldest waiting), with result, handing
 *  its slot back. */
void mailbox_answer(mailbox_t *mb, mailbox_msg_t *m, servo_err_t result);

/** Producer: the oldest answered request, copied with its result (false when none); its slot is
 *  free for a post from then on. */
bool mailbox_answer_take(mailbox_t *mb, mailbox_msg_t *out);

/** Requests waiting for an answer (either side; the consumer's count of what it may take). */
int32_t mailbox_count(const mailbox_t *mb);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_MAILBOX_H */
