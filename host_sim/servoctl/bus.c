/* SPDX-License-Identifier: MIT */
/*
 * servoctl's session on the bus: a command frame out (retried on a full queue), the next frame of
 * our node in, a request and its REPLY, the keepalive that feeds the drive's watchdog, and the
 * messages for silence and refusals. Frames are built and read only by the firmware's codec.
 */
#include <limits.h>
#include <string.h>

#include "servo/app/servo.h"
#include "servo/servo_err.h"
#include "servoctl_internal.h"

const char *servoctl_cmd_name(uint16_t cmd)
{
    const can_codec_msg_t *m = can_codec_find(cmd);
    return (m != NULL) ? m->name : "?";
}

int64_t servoctl_now(const servoctl_session_t *s) { return s->io->now_us(s->io->ctx); }

bool servoctl_interrupted(const servoctl_session_t *s)
{
    return s->env->interrupted != NULL && *s->env->interrupted != 0;
}

/* A command frame; a full transmit queue (ENOBUFS on a flooded bus) is retried for the timeout. */
bool servoctl_send(servoctl_session_t *s, const can_cmd_t *c)
{
    hal_can_frame_t f;
    can_codec_encode_cmd(s->node, c, &f);
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    while (!s->io->send(s->io->ctx, &f)) {
        hal_can_frame_t drop;
        if (servoctl_now(s) >= deadline || servoctl_interrupted(s) || s->io->recv(s->io->ctx, &drop, 1) < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "cannot send %s on %s\n", servoctl_cmd_name(c->cmd), s->iface);
            return false;
        }
    }
    return true;
}

/* KEEPALIVE when one is due (script, log): the drive's watchdog is fed only by commands and these.
 * One that the queue refuses is not retried: the next is due in 0.1 s. */
static void servoctl_keepalive_due(servoctl_session_t *s)
{
    if (!s->keepalive) {
        return;
    }
    const int64_t now = servoctl_now(s);
    if (now < s->next_keepalive_us) {
        return;
    }
    hal_can_frame_t f;
    const can_cmd_t k = {.cmd = CAN_CMD_KEEPALIVE};
    can_codec_encode_cmd(s->node, &k, &f);
    (void)s->io->send(s->io->ctx, &f);
    s->next_keepalive_us = now + SERVOCTL_KEEPALIVE_PERIOD_US;
}

/* The next frame of our node before deadline_us: 1 frame, 0 deadline passed, -1 failure (printed). */
int servoctl_recv(servoctl_session_t *s, int64_t deadline_us, hal_can_frame_t *f)
{
    for (;;) {
        if (servoctl_interrupted(s)) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "interrupted\n");
            return -1;
        }
        servoctl_keepalive_due(s);
        const int64_t now = servoctl_now(s);
        if (now >= deadline_us) {
            return 0;
        }
        int64_t wait_us = deadline_us - now;
        if (s->keepalive && s->next_keepalive_us - now < wait_us) {
            wait_us = s->next_keepalive_us - now;
        }
        const int64_t wait_ms = (wait_us + 999) / 1000; /* rounded up: a 0 ms wait would spin */
        const int r = s->io->recv(s->io->ctx, f, (wait_ms > INT_MAX) ? INT_MAX : (int)wait_ms);
        if (r < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "receive failed on %s\n", s->iface);
            return -1;
        }
        if (r > 0 && f->id <= 0x7FFu && (f->id >> CAN_CODEC_CMD_BITS) == s->node) {
            return 1;
        }
    }
}

int servoctl_no_answer(servoctl_session_t *s, uint16_t cmd)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "no answer from node %u on %s to %s within %g s\n", (unsigned)s->node, s->iface,
            servoctl_cmd_name(cmd), (double)s->timeout_us * 1e-6);
    return SERVOCTL_EXIT_NO_ANSWER;
}

int servoctl_refused(servoctl_session_t *s, const can_reply_t *r)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "%s refused: %s (state=%s)\n", servoctl_cmd_name(r->cmd),
            servo_err_name((servo_err_t)r->reason), servoctl_state_name(r->state));
    return SERVOCTL_EXIT_REFUSED;
}

/* Send c and wait for the REPLY carrying its cmd byte: 0 with *r filled (accepted or not), else 3. */
int servoctl_request(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r)
{
    if (!servoctl_send(s, c)) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        if ((f.id & CAN_CODEC_CMD_MASK) != CAN_CMD_REPLY) {
            continue;
        }
        can_codec_decode_reply(&f, r);
        if (r->cmd == c->cmd) {
            return SERVOCTL_EXIT_OK;
        }
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : servoctl_no_answer(s, c->cmd);
}

/* A command answered by a REPLY: 0 accepted, 1 refused (reason printed), 3 no answer. */
int servoctl_simple(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r)
{
    const int rc = servoctl_request(s, c, r);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    return (r->reason != (uint16_t)SERVO_OK) ? servoctl_refused(s, r) : SERVOCTL_EXIT_OK;
}

void servoctl_ok(servoctl_session_t *s, const can_reply_t *r)
{
    fprintf(s->env->out, "ok state=%s\n", servoctl_state_name(r->state));
}

/* Read every frame already waiting (0 ms waits, at most SERVOCTL_DRAIN_MAX): none of them can
 * answer a request sent after. *heard, *tick: the last heartbeat of the node among them; frames
 * arrive in the order the drive sent them, so the last is its newest, even across a restart.
 * 0, or -1 on a transport failure (printed). */
int servoctl_drain(servoctl_session_t *s, bool *heard, uint32_t *tick)
{
    hal_can_frame_t f;
    for (int32_t i = 0; i < SERVOCTL_DRAIN_MAX; ++i) {
        const int r = s->io->recv(s->io->ctx, &f, 0);
        if (r < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "receive failed on %s\n", s->iface);
            return -1;
        }
        if (r == 0) {
            break;
        }
        if (f.id <= 0x7FFu && (f.id >> CAN_CODEC_CMD_BITS) == s->node && (f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb;
            can_codec_decode_heartbeat(&f, &hb);
            *heard = true;
            *tick = hb.tick;
        }
    }
    return 0;
}
