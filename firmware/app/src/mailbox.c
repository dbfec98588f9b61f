/* SPDX-License-Identifier: MIT */
#include "servo/app/mailbox.h"

#include "hal/hal_board.h"

#define MAILBOX_MASK ((uint16_t)(MAILBOX_DEPTH - 1))

typedef char mailbox_depth_is_power_of_two[((MAILBOX_DEPTH & (MAILBOX_DEPTH - 1)) == 0) ? 1 : -1];

void mailbox_init(mailbox_t *mb)
{
    mb->head = 0u;
    mb->tail = 0u;
}

bool mailbox_post(mailbox_t *mb, const mailbox_msg_t *msg)
{
    const uint16_t head = mb->head;
    const uint16_t next = (uint16_t)((head + 1u) & MAILBOX_MASK);
    if (next == mb->tail) {
        return false;
    }
    mb->slot[head] = *msg;
    hal_board_barrier(); /* the slot must be complete before the consumer can see it */
    mb->head = next;
    return true;
}

bool mailbox_take(mailbox_t *mb, mailbox_msg_t *out)
{
    const uint16_t tail = mb->tail;
    if (tail == mb->head) {
        return false;
    }
    hal_board_barrier(); /* read the slot only after seeing the head that published it */
    *out = mb->slot[tail];
    hal_board_barrier(); /* finish reading before the producer may reuse the slot */
    mb->tail = (uint16_t)((tail + 1u) & MAILBOX_MASK);
    return true;
}

int32_t mailbox_count(const mailbox_t *mb)
{
    const uint16_t used = (uint16_t)((uint16_t)(mb->head - mb->tail) & MAILBOX_MASK);
    return (int32_t)used;
}
