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
servo_meter_sample_t g_servo_meter_q[SERVO_LINK_METER_DEPTH];
volatile uint32_t g_servo_meter_head;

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
    g_servo_meter_head = 0u;
    g_servo_link.meter_tail = 0u;
    g_servo_link.meter_gen = 0u;
    g_servo_link.meter_lost = 0u;
    dist_meter_init(&g_servo_link.meter, 1); /* the first sample brings the window */
    g_servo_link.meter_law = 0u;
    g_servo_link.meter_results = 0u;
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
    return mailbox_answer_take(&g_servo_link.cmd, m);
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

/* One sample into the meter: what the interrupt did with it before issue 19, in the same order
 * (the window set at the configuration swap and the restart at a change of law or lag, or at
 * ENABLE, both before the tick's sample; then the sample). */
static void servo_link_meter_apply(const servo_meter_sample_t *e)
{
    dist_meter_t *dm = &g_servo_link.meter;
    const int32_t window = (int32_t)(e->win_law >> 1);
    if (window != dm->window) {
        dist_meter_set_window(dm, window);
    }
    const uint32_t gen = e->lag_gen & ~SERVO_LINK_METER_LAG_MASK;
    if (gen != g_servo_link.meter_gen) {
        g_servo_link.meter_gen = gen;
        dist_meter_restart(dm);
    }
    const uint32_t lag = e->lag_gen & SERVO_LINK_METER_LAG_MASK;
    if (dist_meter_update(dm, e->d_mm, (int32_t)lag) != 0) {
        g_servo_link.meter_law = (uint16_t)(e->win_law & 1u);
    }
}

/* Fold the samples appended before the interrupt's head was `head` (the head as of the status
 * being computed, so its meter fields are those of the same tick). A slot is read and then the
 * head looked at again: if the interrupt has appended a whole ring over it (before the fold began
 * or while the slot was read), the sample may be torn, so it and the rest are skipped as lost
 * (counted, the window restarted). Background context; O(SERVO_LINK_METER_DEPTH). */
static void servo_link_meter_fold(uint32_t head)
{
    uint32_t i = g_servo_link.meter_tail;
    bool lost = false;
    while (!lost && i != head) {
        hal_board_barrier(); /* the slot after the head read */
        const servo_meter_sample_t e = g_servo_meter_q[i & (SERVO_LINK_METER_DEPTH - 1u)];
        hal_board_barrier();
        if ((g_servo_meter_head - i) > SERVO_LINK_METER_DEPTH) {
            lost = true; /* overwritten while read */
        } else {
            servo_link_meter_apply(&e);
            i += 1u;
        }
    }
    uint32_t tail = head;
    if (lost) {
        /* One loss, one count: the fold starts over from the interrupt's present head (the samples
         * appended since the status's head belong to the window restarted here). */
        g_servo_link.meter_lost += 1u;
        dist_meter_restart(&g_servo_link.meter);
        tail = g_servo_meter_head;
    }
    g_servo_link.meter_tail = tail;
    g_servo_link.meter_results = g_servo_link.meter.seq;
}

/* The meter's fields of a status (and its METER flag) from the background's meter. */
static void servo_link_meter_status(servo_status_t *st)
{
    const dist_meter_t *dm = &g_servo_link.meter;
    st->meter_delta_mm = dm->delta_mm;
    st->meter_mid_mm = dm->mid_mm;
    st->meter_lag = dm->result_lag;
    st->meter_law = g_servo_link.meter_law;
    st->meter_seq = dm->seq;
    st->flags = (uint16_t)((dm->seq > 0u) ? (st->flags | SERVO_FLAG_METER) : (st->flags & ~SERVO_FLAG_METER));
}

uint32_t servo_link_meter_lost(void)
{
    return g_servo_link.meter_lost;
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
        /* The meter's head with the copy: no tick between the two reads of the tick (t0, and the
         * copy's own) means the head read between them is the copied tick's. */
        const uint32_t t0 = servo_isr_tick();
        hal_board_barrier();
        const uint32_t head = g_servo_meter_head;
        hal_board_barrier();
        if (servo_isr_status_copy(&fresh) && fresh.tick == t0) {
            servo_link_meter_fold(head);
            servo_link_meter_status(&fresh);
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
