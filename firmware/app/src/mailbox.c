/* SPDX-License-Identifier: MIT */
#include "servo/app/mailbox.h"

#include "hal/hal_board.h"

#define MAILBOX_MASK ((uint32_t)MAILBOX_DEPTH - 1u)

typedef char mailbox_depth_is_power_of_two[((MAILBOX_DEPTH & (MAILBOX_DEPTH - 1)) == 0) ? 1 : -1];

void mailbox_init(mailbox_t *mb)
{
    mb->head = 0u;
    mb->tail = 0u;
    mb->read = 0u;
}

bool mailbox_post(mailbox_t *mb, const mailbox_msg_t *msg)
{
    const uint32_t head = mb->head;
    const uint32_t next = (head + 1u) & MAILBOX_MASK;
    if (next == mb->read) {
        return false;
    }
    mb->slot[head] = *msg;
    hal_board_barrier(); /* the slot must be complete before the consumer can see it */
    mb->head = next;
    return true;
}

mailbox_msg_t *mailbox_oldest(mailbox_t *mb)
{
    hal_board_barrier(); /* read the slot only after the head that published it (mailbox_count) */
    return &mb->slot[mb->tail];
}

void mailbox_answer(mailbox_t *mb, mailbox_msg_t *m, servo_err_t result)
{
    const uint32_t tail = mb->tail;
    m->result = result;
    hal_board_barrier(); /* the answer (and the reads of the request) before the hand-back */
    mb->tail = (tail + 1u) & MAILBOX_MASK;
}

bool mailbox_answer_take(mailbox_t *mb, mailbox_msg_t *out)
{
    const uint32_t read = mb->read;
    if (read == mb->tail) {
        return false;
    }
    hal_board_barrier(); /* read the answer only after seeing the tail that handed it back */
    *out = mb->slot[read];
    hal_board_barrier(); /* finish reading before a post may reuse the slot */
    mb->read = (read + 1u) & MAILBOX_MASK;
    return true;
}

int32_t mailbox_count(const mailbox_t *mb)
{
    const uint32_t used = (mb->head - mb->tail) & MAILBOX_MASK;
    return (int32_t)used;
}
