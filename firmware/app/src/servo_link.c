/* SPDX-License-Identifier: MIT */
/* The cross-context handover (servo_link.h): background-side functions (and servo_link_init, at
 * boot). Background context throughout; the interrupt's side is inline in the header. */
#include "servo/app/servo_link.h"

#include "servo/app/servo_isr.h"

#define SERVO_LINK_SNAP_TRIES 4 /* seqlock read attempts */

/* After a hand-over is complete: the interrupt looks at the hand-overs when this changed.
 * Background context (as is every function of this file). */
static void servo_link_posted(void)
{
    hal_board_barrier();
    g_servo_link.post_seq = g_servo_link.post_seq + 1u;
}

servo_link_t g_servo_link;

void servo_link_init(void)
{
    g_servo_link.shadow_ready = 0;
    g_servo_link.feed_seq = 0u;
    g_servo_link.post_seq = 0u;
    g_servo_link.estop = 0;
    g_servo_link.disable = 0;
    g_servo_link.snap_seq = 0u;
    g_servo_link.snap_src = 0u;
    g_servo_link.snap_valid = 0;
    g_servo_link.gains_seq = 0u;
    mailbox_init(&g_servo_link.cmd);
    mailbox_init(&g_servo_link.res);
}

bool servo_link_config_pending(void)
{
    return g_servo_link.shadow_ready != 0;
}

bool servo_link_config_post(const servo_rt_t *rt)
{
    if (g_servo_link.shadow_ready != 0) {
        return false;
    }
    /* What a start in the interrupt would otherwise derive (the shadow is free: only we write it). */
    move_profile_prepare(&g_servo_link.shadow_prof, &rt->prof);
    g_servo_link.shadow = *rt;
    hal_board_barrier();
    g_servo_link.shadow_ready = 1;
    servo_link_posted();
    return true;
}

void servo_link_config_post_stopped(const servo_rt_t *rt)
{
    move_profile_prepare(&g_servo_link.shadow_prof, &rt->prof);
    g_servo_link.shadow = *rt;
    hal_board_barrier();
    g_servo_link.shadow_ready = 1;
    servo_link_posted();
}

bool servo_link_cmd_post(const mailbox_msg_t *m)
{
    if (!mailbox_post(&g_servo_link.cmd, m)) {
        return false;
    }
    servo_link_posted();
    return true;
}

bool servo_link_result_take(mailbox_msg_t *m)
{
    return mailbox_take(&g_servo_link.res, m);
}

void servo_link_feed(void)
{
    g_servo_link.feed_seq = g_servo_link.feed_seq + 1u;
}

void servo_link_estop(void)
{
    g_servo_link.estop = 1;
    servo_link_posted();
}

void servo_link_disable(void)
{
    g_servo_link.disable = 1;
    servo_link_posted();
}

bool servo_link_estop_pending(void)
{
    return g_servo_link.estop != 0;
}

bool servo_link_disable_pending(void)
{
    return g_servo_link.disable != 0;
}

/* Recompute snap from the interrupt's state when a tick has run since it was computed (the
 * background is its only writer, so snap_seq is even here unless a test simulates a write under
 * way: then nothing is written). A copy that a tick overlapped is retried; if every try is
 * overlapped snap stays as it was (the read below then returns it, or the last consistent copy). */
static void servo_link_status_refresh(void)
{
    if ((g_servo_link.snap_seq & 1u) != 0u ||
        (g_servo_link.snap_valid != 0 && servo_isr_tick() == g_servo_link.snap_src)) {
        return;
    }
    servo_status_t fresh;
    for (int32_t i = 0; i < SERVO_LINK_SNAP_TRIES; ++i) {
        if (servo_isr_status_copy(&fresh)) {
            g_servo_link.snap_seq = g_servo_link.snap_seq + 1u;
            hal_board_barrier();
            g_servo_link.snap = fresh;
            hal_board_barrier();
            g_servo_link.snap_seq = g_servo_link.snap_seq + 1u;
            g_servo_link.snap_src = fresh.tick;
            g_servo_link.snap_valid = 1;
            return;
        }
    }
}

bool servo_link_status_read(servo_status_t *out)
{
    servo_link_status_refresh();
    for (int32_t i = 0; i < SERVO_LINK_SNAP_TRIES; ++i) {
        const uint32_t s1 = g_servo_link.snap_seq;
        hal_board_barrier();
        *out = g_servo_link.snap;
        hal_board_barrier();
        if ((s1 & 1u) == 0u && s1 == g_servo_link.snap_seq) {
            g_servo_link.snap_last = *out;
            return true;
        }
    }
    *out = g_servo_link.snap_last; /* every try torn: never hand out a torn copy */
    return false;
}

bool servo_link_gains_read(smrc_gains_t *out)
{
    for (int32_t i = 0; i < SERVO_LINK_SNAP_TRIES; ++i) {
        const uint32_t s1 = g_servo_link.gains_seq;
        hal_board_barrier();
        const smrc_gains_t copy = g_servo_link.gains;
        hal_board_barrier();
        if ((s1 & 1u) == 0u && s1 == g_servo_link.gains_seq) {
            *out = copy;
            return true;
        }
    }
    return false;
}
