/* SPDX-License-Identifier: MIT */
/*
 * The background loop: CAN receive, decode, dispatch and answer; command results from the
 * interrupt; heartbeat and telemetry. Background context throughout. It owns servo_bg_t; it asks
 * the interrupt for every state change (servo_link.h) and never decides one from a snapshot:
 * mode commands go to the interrupt, whose state is authoritative; configuration commands wait
 * until every earlier command has been answered, so the state they check is settled.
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

static void servo_bg_send(const hal_can_frame_t *f)
{
    (void)hal_can_send(f); /* a full queue drops the frame: the next heartbeat repeats the state */
}

static void servo_bg_reply(uint16_t cmd, servo_err_t reason, uint16_t detail)
{
    servo_status_t st;
    servo_link_status_read(&st);
    const can_reply_t r = {cmd, (uint16_t)reason, detail, st.state};
    hal_can_frame_t f;
    can_codec_encode_reply(g_servo_bg.node, &r, &f);
    servo_bg_send(&f);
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

static void servo_bg_heartbeat(const servo_status_t *st)
{
    servo_bg_t *g = &g_servo_bg;
    const can_heartbeat_t hb = {st->state, servo_bg_flags(st), st->faults, st->tick};
    hal_can_frame_t f;
    can_codec_encode_heartbeat(g->node, &hb, &f);
    servo_bg_send(&f);
    g->last_hb_tick = st->tick;
    g->hb_sent = 1;
    g->hb_state = hb.state;
    g->hb_faults = hb.faults;
    g->hb_flags = hb.flags;
}

/* Results of interrupt commands become REPLY frames. */
static void servo_bg_results(void)
{
    mailbox_msg_t m;
    for (int32_t i = 0; i < MAILBOX_DEPTH && servo_link_result_take(&m); ++i) {
        g_servo_bg.in_flight -= 1;
        if (m.op == (uint16_t)CAN_CMD_MOVE_TO && m.result == SERVO_OK) {
            g_servo_bg.move_target_mm = m.value; /* for the soft-limit check of servo_cfg_take */
            g_servo_bg.move_target_valid = 1;
        }
        servo_bg_reply(m.op, m.result, 0u);
    }
}

/* Mode commands go to the interrupt after every earlier configuration has reached it (so it
 * decides with it), with room for their results. The interrupt checks the state and the limits. */
static servo_frame_t servo_bg_to_isr(const can_cmd_t *c)
{
    if (g_servo_bg.dirty != 0 || servo_link_config_pending() || g_servo_bg.in_flight >= MAILBOX_DEPTH - 1) {
        return SERVO_FRAME_DEFER;
    }
    const mailbox_msg_t m = {c->cmd, c->mode, c->f0, SERVO_OK};
    if (!servo_link_cmd_post(&m)) {
        return SERVO_FRAME_DEFER;
    }
    g_servo_bg.in_flight += 1;
    return SERVO_FRAME_DONE; /* not fed here: the interrupt feeds its watchdog when it accepts the command */
}

/* Configuration commands wait until the interrupt has answered every earlier command, so the
 * state they check is settled (the interrupt never enters an enabled state or TRACKING on its own). */
static servo_frame_t servo_bg_local(const can_cmd_t *c)
{
    if (g_servo_bg.in_flight > 0) {
        return SERVO_FRAME_DEFER;
    }
    servo_status_t st;
    servo_link_status_read(&st);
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

static servo_frame_t servo_bg_frame(const hal_can_frame_t *f)
{
    if (f->id > 0x7FFu || (f->id >> CAN_CODEC_CMD_BITS) != (uint32_t)g_servo_bg.node) {
        return SERVO_FRAME_DONE; /* not ours (the filter should have dropped it) */
    }
    const can_codec_msg_t *m = can_codec_find(f->id & CAN_CODEC_CMD_MASK);
    if (m != NULL && m->dir == CAN_DIR_TO_HOST) {
        return SERVO_FRAME_DONE; /* a drive message (ours echoed, or a duplicate node): never answer */
    }
    can_cmd_t c;
    const servo_err_t err = can_codec_decode(f, &c);
    if (err != SERVO_OK) {
        servo_bg_reply(c.cmd, err, 0u);
        return SERVO_FRAME_DONE;
    }
    switch (c.cmd) {
    case CAN_CMD_KEEPALIVE:
        servo_link_feed();
        return SERVO_FRAME_DONE;
    case CAN_CMD_GET_STATUS: {
        servo_status_t st;
        servo_link_status_read(&st);
        servo_bg_heartbeat(&st); /* a read: does not feed the watchdog */
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_GET_PARAM: {
        params_value_t v;
        if (params_get(&g_servo_bg.master, (int32_t)c.index, &v) != SERVO_OK) {
            servo_bg_reply(c.cmd, SERVO_E_UNKNOWN, c.index);
        } else {
            hal_can_frame_t out;
            can_codec_encode_param_value(g_servo_bg.node, c.index, &v, &out);
            servo_bg_send(&out);
        }
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_ESTOP:
        servo_link_estop(); /* never queued behind anything */
        servo_bg_reply(c.cmd, SERVO_OK, 0u);
        return SERVO_FRAME_DONE;
    case CAN_CMD_ENABLE:
    case CAN_CMD_DISABLE:
    case CAN_CMD_CLEAR_FAULTS:
    case CAN_CMD_SET_MODE:
    case CAN_CMD_MOVE_TO:
        return servo_bg_to_isr(&c);
    default:
        return servo_bg_local(&c);
    }
}

static void servo_bg_rx(void)
{
    servo_bg_t *g = &g_servo_bg;
    for (int32_t i = 0; i < SERVO_POLL_RX_MAX; ++i) {
        hal_can_frame_t f;
        if (g->has_deferred != 0) {
            f = g->deferred;
        } else if (!hal_can_receive(&f)) {
            return;
        } else {
            /* f holds the frame just received */
        }
        if (servo_bg_frame(&f) == SERVO_FRAME_DEFER) {
            g->deferred = f;
            g->has_deferred = 1;
            return;
        }
        g->has_deferred = 0;
    }
}

static void servo_bg_periodic(const servo_status_t *st)
{
    servo_bg_t *g = &g_servo_bg;
    if (hal_can_bus_off()) {
        g->bus_off_seen = 1;
    }
    const uint16_t flags = servo_bg_flags(st);
    const int32_t hb_ticks = servo_derive_ticks(g->master.hb_period_s, g->rt.ts_s);
    const bool changed = st->state != g->hb_state || st->faults != g->hb_faults ||
                         ((flags ^ g->hb_flags) & (SERVO_FLAG_BAND | SERVO_FLAG_SMRC | SERVO_FLAG_MOVE_DONE)) != 0u;
    if (g->hb_sent == 0 || changed || (int32_t)(st->tick - g->last_hb_tick) >= hb_ticks) {
        servo_bg_heartbeat(st);
    }
    const int32_t tl_ticks = servo_derive_ticks(g->master.telem_period_s, g->rt.ts_s);
    if (g->master.telem_period_s > 0.0f && (int32_t)(st->tick - g->last_telem_tick) >= tl_ticks) {
        g->last_telem_tick = st->tick;
        hal_can_frame_t f;
        const uint16_t node = g->node;
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_POS, st->pos_mm, st->err_mm, &f);
        servo_bg_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_CTRL, st->s_mm, st->cmd_v, &f);
        servo_bg_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_BAND, st->band_mm, g->meter_band_mm, &f);
        servo_bg_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_METER, st->meter_delta_mm, st->meter_mid_mm, &f);
        servo_bg_send(&f);
    }
}

void servo_poll(void)
{
    servo_bg_results();
    servo_cfg_publish();
    servo_bg_rx();
    servo_status_t st;
    servo_link_status_read(&st);
    servo_cfg_meter(&st);
    servo_bg_periodic(&st);
}
