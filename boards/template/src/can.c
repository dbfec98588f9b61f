/* SPDX-License-Identifier: MIT */
/*
 * hal_can.h for the board template: classic CAN 2.0A at BOARD_CAN_BITRATE_BPS. boards/common
 * gives the bit timing (can_bit_timing_compute, packed into the controller's register by the
 * port) and the software queues (frame_queue) that keep frames in order in front of the
 * controller's transmit objects and behind its receive FIFO. Background context throughout.
 */
#include "hal/hal_can.h"

#include "board_common/can_bit_timing.h"
#include "board_common/frame_queue.h"
#include "board_template/board.h"

static frame_queue_t g_tx; /* PORT: frames waiting for a free transmit object */
static frame_queue_t g_rx; /* PORT: frames read out of the receive FIFO */

/* PORT: the controller's limits (prescaler, TSEG1, TSEG2, SJW) and its CAN clock. */
static const can_bit_timing_limits_t k_limits = {512u, 2u, 256u, 1u, 128u, 128u};
static can_bit_timing_t g_timing;

/* Boot context. PORT: clock the controller and its pins, enter init mode, write the bit timing
 * (stay off the bus when can_bit_timing_compute refuses), accept all until servo_init filters. */
void board_can_init(void)
{
    frame_queue_reset(&g_tx);
    frame_queue_reset(&g_rx);
    g_template_regs.can_filter_match = 0u;
    g_template_regs.can_filter_mask = 0u;
    g_template_regs.can_bus_off = !can_bit_timing_compute((uint32_t)TEMPLATE_SYSCLK_HZ, BOARD_CAN_BITRATE_BPS,
                                                          &k_limits, &g_timing);
}

bool template_can_deliver(const hal_can_frame_t *frame)
{
    if ((frame->id & g_template_regs.can_filter_mask) !=
        (g_template_regs.can_filter_match & g_template_regs.can_filter_mask)) {
        return false;
    }
    return frame_queue_push(&g_rx, frame);
}

bool template_can_take_sent(hal_can_frame_t *frame)
{
    return frame_queue_pop(&g_tx, frame);
}

/* hal_can_send: background context. Queue in order; false when full. PORT: pump the queue
 * into free transmit objects first (one TX object or a TX FIFO, so nothing overtakes). */
bool hal_can_send(const hal_can_frame_t *frame)
{
    return frame_queue_push(&g_tx, frame);
}

/* hal_can_receive: background context. The oldest received frame; false when none.
 * PORT: drain the receive FIFO into g_rx first. */
bool hal_can_receive(hal_can_frame_t *frame)
{
    return frame_queue_pop(&g_rx, frame);
}

/* hal_can_set_filter: background context. (id & mask) == (match & mask), standard data frames
 * only; frames already received stay readable. PORT: drain first, then rewrite the filter. */
void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    g_template_regs.can_filter_match = match;
    g_template_regs.can_filter_mask = mask;
}

/* hal_can_bus_off: background context. PORT: the status bit; start the recovery if it needs
 * software (FDCAN: clear INIT; DCAN: auto bus-on). */
bool hal_can_bus_off(void)
{
    return g_template_regs.can_bus_off;
}
