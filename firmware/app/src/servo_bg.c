/* SPDX-License-Identifier: MIT */
/*
 * The background loop: CAN receive, decode, dispatch and answer; command results from the
 * interrupt; heartbeat and telemetry. Background context throughout. It owns servo_bg_t; it asks
 * the interrupt for every state change (servo_link.h) and never decides one from a snapshot:
 * mode commands go to the interrupt, whose state is authoritative; configuration commands wait
 * until every earlier command has been answered, so the state they check is settled.
 *
 * The bus is read at every poll, also while a frame waits (the waiting ones keep their order in
 * rxq), as long as the answer of a frame read would have room; otherwise frames stay in the
 * controller (back-pressure: none is lost). KEEPALIVE feeds the watchdog when read. ESTOP and
 * DISABLE act when read: a request the interrupt takes at its next tick, after that tick's commands.
 * The mode commands still waiting in rxq were sent before it but would run after it: refused
 * (SERVO_E_ABORTED). Nothing else leaves rxq until the request is taken and answered (with the state
 * it left). Answers (REPLY, PARAM_VALUE, GET_STATUS's HEARTBEAT) are never dropped: one the
 * controller refuses waits in txq and goes first at the next poll; cyclic heartbeats and telemetry
 * go only when txq is empty (telemetry the controller refuses is dropped).
 */
#include <stdbool.h>
#include <stddef.h>

#include "hal/hal_can.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"

#define SERVO_POLL_RX_MAX 16 /* frames per servo_poll: bounds the background slice */

servo_bg_t g_servo_bg;

typedef enum { SERVO_FRAME_DONE = 0, SERVO_FRAME_DEFER = 1 } servo_frame_t;

/* Room for one more answer: those in txq and the ESTOP/DISABLE replies owed count. */
static bool servo_bg_tx_room(void)
{
    const servo_bg_t *g = &g_servo_bg;
    return g->txq_count + g->estop_due + g->disable_due < SERVO_BG_TXQ;
}

/* An answer: to the controller when none waits, else behind the waiting ones (order kept). */
static void servo_bg_answer(const hal_can_frame_t *f)
{
    servo_bg_t *g = &g_servo_bg;
    if (g->txq_count == 0) {
        if (hal_can_send(f)) {
            return;
        }
    }
    if (g->txq_count < SERVO_BG_TXQ) { /* always: every answer had room (servo_bg_tx_room) */
        g->txq[(g->txq_head + g->txq_count) % SERVO_BG_TXQ] = *f;
        g->txq_count += 1;
    }
}

/* The answers that waited, oldest first, while the controller takes them. */
static void servo_bg_tx_flush(void)
{
    servo_bg_t *g = &g_servo_bg;
    for (int32_t i = 0; i < SERVO_BG_TXQ && g->txq_count > 0; ++i) {
        if (!hal_can_send(&g->txq[g->txq_head])) {
            return;
        }
        g->txq_head = (g->txq_head + 1) % SERVO_BG_TXQ;
        g->txq_count -= 1;
    }
}

static void servo_bg_reply(uint16_t cmd, servo_err_t reason, uint16_t detail)
{
    servo_status_t st;
    (void)servo_link_status_read(&st); /* the state byte: the last consistent copy will do */
    const can_reply_t r = {cmd, (uint16_t)reason, detail, st.state};
    hal_can_frame_t f;
    can_codec_encode_reply(g_servo_bg.node, &r, &f);
    servo_bg_answer(&f);
}

static uint16_t servo_bg_flags(const servo_status_t *st)
{
    uint32_t f = st->flags;
    if (g_servo_bg.defaults_loaded != 0) {
        f |= SERVO_FLAG_DEFAULTS;
    }
    if (g_servo_bg.bus_off_seen != 0) {
        f |= SERVO_FLAG_BUS_OFF;
    }
    return (uint16_t)f;
}

/* GET_STATUS's heartbeat is an answer; a cyclic one counts as sent only when the controller took
 * it (else the next poll tries again). */
static void servo_bg_heartbeat(const servo_status_t *st, bool answer)
{
    servo_bg_t *g = &g_servo_bg;
    const can_heartbeat_t hb = {st->state, servo_bg_flags(st), st->faults, st->tick};
    hal_can_frame_t f;
    can_codec_encode_heartbeat(g->node, &hb, &f);
    if (answer) {
        servo_bg_answer(&f);
    } else if (!hal_can_send(&f)) {
        return;
    } else {
        /* sent */
    }
    g->last_hb_tick = st->tick;
    g->hb_sent = 1;
    g->hb_state = hb.state;
    g->hb_faults = hb.faults;
    g->hb_flags = hb.flags;
}

/* Results of interrupt commands become REPLY frames; then the ESTOP and DISABLE the interrupt has
 * taken (after those commands, so their replies follow). Each waits for room, in that order. */
static void servo_bg_results(void)
{
    servo_bg_t *g = &g_servo_bg;
    mailbox_msg_t m;
    for (int32_t i = 0; i < MAILBOX_DEPTH; ++i) {
        if (!servo_bg_tx_room()) {
            return;
        }
        if (!servo_link_result_take(&m)) {
            break;
        }
        g->in_flight -= 1;
        if (m.op == (uint16_t)CAN_CMD_MOVE_TO && m.result == SERVO_OK) {
            g->move_target_mm = m.value; /* for the soft-limit check of servo_cfg_take */
            g->move_target_valid = 1;
        }
        servo_bg_reply(m.op, m.result, 0u);
    }
    /* Never refused by the transition table: taken is done; the REPLY carries the state it left. */
    for (int32_t i = 0; i < SERVO_BG_TXQ && g->disable_due > 0 && !servo_link_disable_pending(); ++i) {
        g->disable_due -= 1;
        servo_bg_reply((uint16_t)CAN_CMD_DISABLE, SERVO_OK, 0u);
    }
    for (int32_t i = 0; i < SERVO_BG_TXQ && g->estop_due > 0 && !servo_link_estop_pending(); ++i) {
        g->estop_due -= 1;
        servo_bg_reply((uint16_t)CAN_CMD_ESTOP, SERVO_OK, 0u);
    }
}

/* Mode commands go to the interrupt after every earlier configuration has reached it (so it
 * decides with it), with room for their results. The interrupt checks the state and the limits. */
static servo_frame_t servo_bg_to_isr(const can_cmd_t *c)
{
    if (g_servo_bg.dirty != 0 || servo_link_config_pending() || g_servo_bg.in_flight >= MAILBOX_DEPTH - 1) {
        return SERVO_FRAME_DEFER;
    }
    /* EXCITE's own three values ride in its slot: amp_v as the float, bits as arg, bit_ticks as
     * arg2 (the message's second small integer), so the interrupt takes the command whole and a
     * refused EXCITE leaves nothing behind. Through the configuration path (as EXCITE_CFG's window
     * and following limit go: settings that outlive one command) they would be background state a
     * refusal had already changed, and every EXCITE would cost a configuration swap. */
    const bool excite = c->cmd == (uint16_t)CAN_CMD_EXCITE;
    const mailbox_msg_t m = {c->cmd, excite ? c->ex.bits : c->mode, excite ? c->ex.amp_v : c->f0, SERVO_OK,
                             excite ? c->ex.bit_ticks : 0u};
    if (!servo_link_cmd_post(&m)) {
        return SERVO_FRAME_DEFER;
    }
    g_servo_bg.in_flight += 1;
    return SERVO_FRAME_DONE; /* not fed here: the interrupt feeds its watchdog when it accepts the command */
}

/* Configuration commands wait until the interrupt has answered every earlier command, so the
 * state they check is settled (the interrupt never enters an enabled state or TRACKING on its own),
 * and until a consistent status can be read: never decided on a torn one. */
static servo_frame_t servo_bg_local(const can_cmd_t *c)
{
    if (g_servo_bg.in_flight > 0) {
        return SERVO_FRAME_DEFER;
    }
    servo_status_t st;
    if (!servo_link_status_read(&st)) {
        return SERVO_FRAME_DEFER;
    }
    const servo_err_t err = servo_cfg_command(c, &st);
    if (err == SERVO_OK) {
        servo_link_feed();
    }
    servo_bg_reply(c->cmd, err, (c->cmd == CAN_CMD_SET_PARAM) ? c->index : 0u); /* from the old node ID */
    if (err == SERVO_OK && (c->cmd == CAN_CMD_SET_PARAM || c->cmd == CAN_CMD_RESTORE)) {
        servo_cfg_apply_board();
    }
    return SERVO_FRAME_DONE;
}

/* The mode commands (the interrupt decides them; a later ESTOP or DISABLE refuses those waiting).
 * Any context (pure). */
static bool servo_bg_is_mode(uint16_t cmd)
{
    return cmd == (uint16_t)CAN_CMD_ENABLE || cmd == (uint16_t)CAN_CMD_CLEAR_FAULTS ||
           cmd == (uint16_t)CAN_CMD_SET_MODE || cmd == (uint16_t)CAN_CMD_MOVE_TO || cmd == (uint16_t)CAN_CMD_EXCITE;
}

/* REC_ARM: a capture of the whole buffer (RECORDER_CAPACITY records), pre = length * pct / 100
 * records before the trigger; the recorder checks the rest (recorder_arm: channel, state, pre with
 * NOW, a pending request, a capture running). Not while the capture is being uploaded: the arm
 * would overwrite what the host is reading (SERVO_E_BUSY). The background owns the request, the
 * interrupt takes it at its next tick. REPLY detail: the recorder's state as of the last tick.
 * Background context. */
static servo_err_t servo_bg_rec_arm(const can_rec_arm_t *a)
{
    recorder_t *rec = servo_isr_recorder();
    if (block_xfer_phase(&g_servo_bg.xfer) != BLOCK_XFER_IDLE) {
        return SERVO_E_BUSY;
    }
    const int32_t length = RECORDER_CAPACITY;
    recorder_config_t cfg;
    cfg.trigger = (recorder_trigger_t)a->trigger;
    cfg.channel = (a->trigger == (uint16_t)RECORDER_TRIG_STATE) ? RECORDER_CH_POS_COUNTS : (recorder_channel_t)a->sel;
    cfg.state = (a->trigger == (uint16_t)RECORDER_TRIG_STATE) ? a->sel : 0u;
    cfg.level = a->level;
    cfg.decimation = (int32_t)a->decimation;
    cfg.length = length;
    cfg.pre = (int32_t)(((int32_t)a->pre_pct * length) / 100); /* <= 99 x 2^20 / 6: fits int32_t */
    return recorder_arm(rec, &cfg);
}

/* The controller's transmit for the block upload's segments. Background context. */
static bool servo_bg_xfer_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    return hal_can_send(f);
}

/* UPLOAD in its turn: the server's answer (a REPLY with the phase, or UPLOAD_INFO), or nothing
 * (START, ACK: the segments go out from servo_poll). Background context. */
static void servo_bg_upload(const can_upload_t *up)
{
    servo_bg_t *g = &g_servo_bg;
    block_xfer_answer_t ans;
    const block_xfer_ans_kind_t k = block_xfer_command(&g->xfer, g->node, up, servo_isr_tick(), &ans);
    if (k != BLOCK_XFER_ANS_REPLY || ans.reason == SERVO_OK) {
        /* a host reading a capture is alive, as a KEEPALIVE says; a refused frame feeds nothing
         * (the protocol's rule for every command) */
        servo_link_feed();
    }
    if (k == BLOCK_XFER_ANS_REPLY) {
        servo_bg_reply((uint16_t)CAN_CMD_UPLOAD, ans.reason, ans.detail);
    } else if (k == BLOCK_XFER_ANS_FRAME) {
        servo_bg_answer(&ans.frame);
    } else {
        /* the segments follow */
    }
}

/* A frame of ours in its turn (not KEEPALIVE, ESTOP or DISABLE: servo_bg_take). At most one answer. */
static servo_frame_t servo_bg_frame(const hal_can_frame_t *f)
{
    can_cmd_t c;
    const servo_err_t err = can_codec_decode(f, &c);
    if (err != SERVO_OK) {
        /* an UPLOAD's refusal carries the transfer's phase, as the server's own refusals do */
        const bool up = c.cmd == (uint16_t)CAN_CMD_UPLOAD;
        servo_bg_reply(c.cmd, err, up ? (uint16_t)block_xfer_phase(&g_servo_bg.xfer) : 0u);
        return SERVO_FRAME_DONE;
    }
    switch (c.cmd) {
    case CAN_CMD_UPLOAD:
        servo_bg_upload(&c.up);
        return SERVO_FRAME_DONE;
    case CAN_CMD_REC_ARM:
    case CAN_CMD_REC_STOP: {
        recorder_t *rec = servo_isr_recorder();
        const servo_err_t r = (c.cmd == (uint16_t)CAN_CMD_REC_ARM) ? servo_bg_rec_arm(&c.rec) : recorder_stop(rec);
        if (r == SERVO_OK) {
            servo_link_feed(); /* an accepted command, as servo_bg_local's */
        }
        servo_bg_reply(c.cmd, r, (uint16_t)recorder_state(rec));
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_CAPTURE_STATUS: {
        /* a read (does not feed the watchdog): the recorder's and the excitation's state as of
         * the interrupt's last tick, the latter through the status computed from its state; after
         * every earlier command was answered (an EXCITE before it is seen taken or refused) */
        servo_status_t st;
        if (g_servo_bg.in_flight > 0 || !servo_link_status_read(&st)) {
            return SERVO_FRAME_DEFER;
        }
        const uint32_t detail = ((uint32_t)recorder_state(servo_isr_recorder()) & 0xFFu) |
                                (((uint32_t)st.excite_state & 0xFFu) << 8);
        servo_bg_reply(c.cmd, SERVO_OK, (uint16_t)detail);
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_GET_STATUS: {
        servo_status_t st;
        if (!servo_link_status_read(&st)) {
            return SERVO_FRAME_DEFER;
        }
        servo_bg_heartbeat(&st, true); /* a read: does not feed the watchdog */
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_GET_PARAM: {
        params_value_t v;
        if (params_get(&g_servo_bg.master, (int32_t)c.index, &v) != SERVO_OK) {
            servo_bg_reply(c.cmd, SERVO_E_UNKNOWN, c.index);
        } else {
            hal_can_frame_t out;
            can_codec_encode_param_value(g_servo_bg.node, c.index, &v, &out);
            servo_bg_answer(&out);
        }
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_ENABLE:
    case CAN_CMD_CLEAR_FAULTS:
    case CAN_CMD_SET_MODE:
    case CAN_CMD_MOVE_TO:
    case CAN_CMD_EXCITE:
        return servo_bg_to_isr(&c);
    default:
        return servo_bg_local(&c);
    }
}

/* ESTOP or DISABLE: requested at once; the mode commands still waiting were sent before it, and
 * the interrupt would run them after it: refused instead (answered in their turn). */
static void servo_bg_stop(uint16_t cmd)
{
    servo_bg_t *g = &g_servo_bg;
    for (int32_t i = 0; i < g->rxq_count && i < SERVO_BG_RXQ; ++i) {
        servo_bg_rx_t *e = &g->rxq[(g->rxq_head + i) % SERVO_BG_RXQ];
        if (e->mode != 0) {
            e->aborted = 1;
        }
    }
    if (cmd == (uint16_t)CAN_CMD_ESTOP) {
        servo_link_estop();
        g->estop_due += 1;
    } else {
        servo_link_disable();
        g->disable_due += 1;
    }
}

/* A frame just read. Not ours: dropped. KEEPALIVE, ESTOP, DISABLE: at once. The others in their
 * turn: at once when none waits, else behind the waiting ones, or refused busy when rxq is full
 * (servo_bg_rx left room for that answer). */
static void servo_bg_take(const hal_can_frame_t *f)
{
    servo_bg_t *g = &g_servo_bg;
    if (f->id > 0x7FFu || (f->id >> CAN_CODEC_CMD_BITS) != (uint32_t)g->node) {
        return; /* not ours (the filter should have dropped it) */
    }
    const can_codec_msg_t *m = can_codec_find(f->id & CAN_CODEC_CMD_MASK);
    if (m != NULL && m->dir == CAN_DIR_TO_HOST) {
        return; /* a drive message (ours echoed, or a duplicate node): never answer */
    }
    can_cmd_t c;
    const bool valid = can_codec_decode(f, &c) == SERVO_OK;
    if (valid && c.cmd == (uint16_t)CAN_CMD_KEEPALIVE) {
        servo_link_feed();
        return;
    }
    if (valid && (c.cmd == (uint16_t)CAN_CMD_ESTOP || c.cmd == (uint16_t)CAN_CMD_DISABLE)) {
        servo_bg_stop(c.cmd);
        return;
    }
    if (g->rxq_count == 0 && g->estop_due == 0 && g->disable_due == 0) {
        if (servo_bg_frame(f) == SERVO_FRAME_DONE) {
            return; /* none waits: in its turn now */
        }
    }
    if (g->rxq_count >= SERVO_BG_RXQ) {
        servo_bg_reply((uint16_t)(f->id & CAN_CODEC_CMD_MASK), SERVO_E_BUSY, 0u);
        return;
    }
    servo_bg_rx_t *e = &g->rxq[(g->rxq_head + g->rxq_count) % SERVO_BG_RXQ];
    e->frame = *f;
    e->mode = (valid && servo_bg_is_mode(c.cmd)) ? 1 : 0;
    e->aborted = 0;
    g->rxq_count += 1;
}

/* The waiting frames in order (none while an ESTOP or DISABLE is owed its answer: they come after
 * it), then the bus while an answer would have room. */
static void servo_bg_rx(void)
{
    servo_bg_t *g = &g_servo_bg;
    for (int32_t i = 0; i < SERVO_BG_RXQ && g->rxq_count > 0 && servo_bg_tx_room(); ++i) {
        if (g->estop_due > 0 || g->disable_due > 0) {
            break;
        }
        const servo_bg_rx_t *e = &g->rxq[g->rxq_head];
        if (e->aborted != 0) {
            servo_bg_reply((uint16_t)(e->frame.id & CAN_CODEC_CMD_MASK), SERVO_E_ABORTED, 0u);
        } else if (servo_bg_frame(&e->frame) == SERVO_FRAME_DEFER) {
            break;
        } else {
            /* done */
        }
        g->rxq_head = (g->rxq_head + 1) % SERVO_BG_RXQ;
        g->rxq_count -= 1;
    }
    for (int32_t i = 0; i < SERVO_POLL_RX_MAX && servo_bg_tx_room(); ++i) {
        hal_can_frame_t f;
        if (!hal_can_receive(&f)) {
            return;
        }
        servo_bg_take(&f);
    }
}

/* Cyclic heartbeats and telemetry give way to answers: sent only when none waits. A non-zero
 * period is at least one tick (at most one of each per tick however often the loop polls). */
static void servo_bg_periodic(const servo_status_t *st)
{
    servo_bg_t *g = &g_servo_bg;
    if (hal_can_bus_off()) {
        g->bus_off_seen = 1;
    }
    if (g->txq_count > 0) {
        return;
    }
    const uint16_t flags = servo_bg_flags(st);
    const int32_t hb_ticks = servo_derive_timeout_ticks(g->master.hb_period_s, g->rt.ts_s);
    const bool changed = st->state != g->hb_state || st->faults != g->hb_faults ||
                         ((flags ^ g->hb_flags) & (SERVO_FLAG_BAND | SERVO_FLAG_SMRC | SERVO_FLAG_MOVE_DONE)) != 0u;
    if (g->hb_sent == 0 || changed || (int32_t)(st->tick - g->last_hb_tick) >= hb_ticks) {
        servo_bg_heartbeat(st, false);
    }
    const int32_t tl_ticks = servo_derive_timeout_ticks(g->master.telem_period_s, g->rt.ts_s);
    if (tl_ticks > 0 && (int32_t)(st->tick - g->last_telem_tick) >= tl_ticks) {
        g->last_telem_tick = st->tick;
        hal_can_frame_t f;
        const uint16_t node = g->node;
        /* a frame the controller refuses is dropped: the next period repeats the values */
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_POS, st->pos_mm, st->err_mm, &f);
        (void)hal_can_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_CTRL, st->s_mm, st->cmd_v, &f);
        (void)hal_can_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_BAND, st->band_mm, g->meter_band_mm, &f);
        (void)hal_can_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_METER, st->meter_delta_mm, st->meter_mid_mm, &f);
        (void)hal_can_send(&f);
    }
}

/* The block upload's segments: only when no answer waits (answers go first), at most
 * SERVO_BG_XFER_FRAMES per poll; the server's own abort (timeout, source unreadable) is answered
 * with a REPLY {UPLOAD, reason, detail idle}. Background context. */
static void servo_bg_xfer_poll(void)
{
    servo_bg_t *g = &g_servo_bg;
    if (g->txq_count > 0 || !servo_bg_tx_room()) {
        return;
    }
    const servo_err_t err =
        block_xfer_poll(&g->xfer, g->node, servo_isr_tick(), SERVO_BG_XFER_FRAMES, servo_bg_xfer_send, NULL);
    if (err != SERVO_OK) {
        servo_bg_reply((uint16_t)CAN_CMD_UPLOAD, err, (uint16_t)BLOCK_XFER_IDLE);
    }
}

void servo_bg_boot(void)
{
    servo_bg_t *g = &g_servo_bg;
    (void)block_xfer_init(&g->xfer, (uint32_t)servo_derive_timeout_ticks(SERVO_BG_XFER_TIMEOUT_S, g->rt.ts_s));
    block_xfer_source_t src;
    block_xfer_recorder_source(servo_isr_recorder(), &src);
    (void)block_xfer_set_source(&g->xfer, (uint16_t)BLOCK_XFER_OBJECT_CAPTURE, &src); /* idle: OK */
}

void servo_poll(void)
{
    servo_bg_tx_flush();
    servo_bg_results();
    servo_cfg_publish();
    servo_bg_rx();
    servo_bg_xfer_poll();
    servo_status_t st;
    (void)servo_link_status_read(&st); /* the last consistent copy will do for the cyclic frames */
    servo_cfg_meter(&st);
    servo_bg_periodic(&st);
}
