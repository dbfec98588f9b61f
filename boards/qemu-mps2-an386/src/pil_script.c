/* SPDX-License-Identifier: MIT */
/* The processor-in-the-loop session (pil_script.h): one source for the QEMU image and the host
 * program, so both run exactly the same commands at the same ticks. */
#include "board_qemu/pil_script.h"

#include <string.h>

#include "servo/app/can_codec.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"
#include "servo/app/recorder.h"

#define PIL_NODE 1u
#define PIL_KEEPALIVE_TICKS 20 /* the watchdog (host_timeout_s 0.5 s) wants one every 50 ticks */

typedef struct {
    int32_t tick;
    uint16_t cmd;
    uint16_t mode;
    float f0, f1;
} pil_step_t;

/* (The capture images, PIL_CAPTURE: the recorder armed first with a level trigger that never
 * fires, every tick kept into its ring of 1365 records; with PIL_CAPTURE_TRIGGERED, one that
 * fires on a moving tick.) Enable, move (retargeted half way: a
 * command taken on a moving tick), track (SMRC engages after a period on the path; the approach
 * from 11 mm to the crest at 12 mm), switch back, disable. Tracking 2 mm at 1 Hz (N = 100) around
 * 10 mm: path velocity 12.6 mm/s, acceleration 79 mm/s^2, inside the default move limits (100 mm/s,
 * 200 mm/s^2). */
static const pil_step_t k_steps[] = {
    {5, CAN_CMD_SET_TRACKING, 0u, 2.0f, 1.0f},
    {6, CAN_CMD_SET_TRACKING_OFFSET, 0u, 10.0f, 0.0f},
#ifdef PIL_CAPTURE
    {8, CAN_CMD_REC_ARM, 0u, 0.0f, 0.0f}, /* the capture image: every tick recorded */
#endif
    {10, CAN_CMD_ENABLE, 0u, 0.0f, 0.0f},
    {30, CAN_CMD_MOVE_TO, 0u, 10.0f, 0.0f},
    {50, CAN_CMD_MOVE_TO, 0u, 11.0f, 0.0f},
    {130, CAN_CMD_SET_MODE, 3u, 0.0f, 0.0f},
    {470, CAN_CMD_MOVE_TO, 0u, 0.0f, 0.0f},
    {600, CAN_CMD_DISABLE, 0u, 0.0f, 0.0f},
};
#define PIL_N_STEPS ((int32_t)(sizeof k_steps / sizeof k_steps[0]))

/* The states the drive must pass through, in order. */
static const uint16_t k_states[] = {
    SERVO_STATE_DISABLED, SERVO_STATE_HOLD, SERVO_STATE_POSITIONING, SERVO_STATE_TRACKING,
    SERVO_STATE_POSITIONING, SERVO_STATE_DISABLED,
};
#define PIL_N_STATES ((int32_t)(sizeof k_states / sizeof k_states[0]))

static struct {
    int32_t n_states;  /* how many of k_states were reached, in order */
    uint16_t last_state;
    int32_t seen_status;
    int32_t wrong_state; /* a state off the expected sequence */
    int32_t smrc_seen;   /* SMRC engaged while tracking */
    int32_t faults;      /* a fault bit was latched */
    int32_t replies, refused;
} g_pil;

servo_err_t pil_script_boot_smrc_pp(void)
{
    servo_params_t p;
    params_defaults(&p);
    p.law_form = 2;
    return nvm_block_save(&p);
}

void pil_script_reset(void)
{
    memset(&g_pil, 0, sizeof g_pil);
}

bool pil_script_frame(int32_t k, int32_t i, hal_can_frame_t *out)
{
    can_cmd_t c;
    int32_t left = i;
    for (int32_t j = 0; j < PIL_N_STEPS; ++j) {
        if (k_steps[j].tick != k) {
            continue;
        }
        if (left > 0) {
            --left;
            continue;
        }
        memset(&c, 0, sizeof c);
        c.cmd = k_steps[j].cmd;
        c.mode = k_steps[j].mode;
        c.f0 = k_steps[j].f0;
        c.f1 = k_steps[j].f1;
        if (c.cmd == (uint16_t)CAN_CMD_REC_ARM) {
            c.rec.trigger = (uint16_t)RECORDER_TRIG_RISE;
#ifdef PIL_CAPTURE_TRIGGERED
            /* r rises through 10.5 mm on the retargeted move's way to 11 mm (a moving tick): the
             * trigger's own tick, then TRIGGERED (the count-down) for the rest of the session,
             * which ends before the half of the ring after the trigger is full. */
            c.rec.sel = (uint16_t)RECORDER_CH_REF_MM;
            c.rec.level = 10.5f;
            c.rec.pre_pct = 50u;
#else
            /* A level trigger that the session never meets (|e| stays far below 1 m): ARMED with
             * every tick kept, the recorder's dearest steady phase (the level test on each kept
             * record; a triggered capture only counts down). */
            c.rec.sel = (uint16_t)RECORDER_CH_ERR_MM;
            c.rec.level = 1000.0f;
#endif
            c.rec.decimation = 1u;
        }
        can_codec_encode_cmd(PIL_NODE, &c, out);
        return true;
    }
    if (left == 0 && k % PIL_KEEPALIVE_TICKS == 0) {
        memset(&c, 0, sizeof c);
        c.cmd = CAN_CMD_KEEPALIVE;
        can_codec_encode_cmd(PIL_NODE, &c, out);
        return true;
    }
    return false;
}

void pil_script_observe_frame(const hal_can_frame_t *f)
{
    if (f->id == can_codec_id(PIL_NODE, CAN_CMD_REPLY)) {
        can_reply_t r;
        can_codec_decode_reply(f, &r);
        g_pil.replies += 1;
        if (r.reason != 0u) {
            g_pil.refused += 1;
        }
    }
}

void pil_script_observe_status(const servo_status_t *st)
{
    if (st->faults != 0u) {
        g_pil.faults += 1;
    }
    if (!g_pil.seen_status || st->state != g_pil.last_state) {
        if (g_pil.n_states < PIL_N_STATES && st->state == k_states[g_pil.n_states]) {
            g_pil.n_states += 1;
        } else {
            g_pil.wrong_state += 1;
        }
        g_pil.last_state = st->state;
        g_pil.seen_status = 1;
    }
    if (st->state == SERVO_STATE_TRACKING && (st->flags & SERVO_FLAG_SMRC) != 0u) {
        g_pil.smrc_seen = 1;
    }
}

int32_t pil_script_result(void)
{
    int32_t commands = 0;
    for (int32_t j = 0; j < PIL_N_STEPS; ++j) {
        commands += (k_steps[j].cmd != CAN_CMD_KEEPALIVE) ? 1 : 0;
    }
    if (g_pil.faults != 0) {
        return 11;
    }
    if (g_pil.wrong_state != 0 || g_pil.n_states != PIL_N_STATES) {
        return 12;
    }
    if (!g_pil.smrc_seen) {
        return 13;
    }
    if (g_pil.refused != 0 || g_pil.replies != commands) {
        return 14;
    }
    return 0;
}

static int32_t put_hex(char *p, uint32_t v, int32_t digits)
{
    static const char k_hex[] = "0123456789abcdef";
    for (int32_t d = digits - 1; d >= 0; --d) {
        p[d] = k_hex[v & 0xFu];
        v >>= 4;
    }
    return digits;
}

static uint32_t bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

int32_t pil_script_trace_line(char *buf, const servo_status_t *st)
{
    int32_t n = 0;
    n += put_hex(buf + n, st->tick, 8);
    buf[n++] = ' ';
    n += put_hex(buf + n, st->state, 1);
    buf[n++] = ' ';
    n += put_hex(buf + n, st->flags, 2);
    buf[n++] = ' ';
    n += put_hex(buf + n, bits(st->pos_mm), 8);
    buf[n++] = ' ';
    n += put_hex(buf + n, bits(st->ref_mm), 8);
    buf[n++] = ' ';
    n += put_hex(buf + n, bits(st->cmd_v), 8);
    buf[n++] = '\n';
    buf[n] = '\0';
    return n;
}
