/* SPDX-License-Identifier: MIT */
/*
 * Fuzz target: the CAN frame decoder with the whole command dispatcher behind it. Each input boots
 * a drive on the host board (the paper's plant, erased NVM) and is split into frames applied
 * between control interrupts, as a host on the bus would send them:
 *
 *   byte 0: bits 0-4 cmd, bits 5-7 where: 0-5 the drive's node, 6 another node, 7 a raw 11-bit id
 *           (then 2 more bytes, little-endian)
 *   byte 1: bits 0-3 DLC 0..15 (the codec must refuse 9..15), bits 4-7 ticks to run after the answer
 *   then min(DLC, 8) data bytes (missing bytes read as 0).
 *
 * After each frame the drive runs until it has answered (at most FUZZ_ANSWER_TICKS ticks), then the
 * frame's extra ticks. Checked (abort() on a violation, so libFuzzer reports it as a crash):
 *   - a refused frame changes nothing: a frame the background refuses at once (a REPLY with a
 *     non-zero reason in the same servo_poll), a frame the drive ignores (another node's, a drive
 *     message's ID) and a successful GET_PARAM leave the hash of the drive's whole state equal
 *     (the interrupt's state and rings, servo_test_state_hash; the background's g_servo_bg; the
 *     handover g_servo_link; the NVM words);
 *   - a refused or ignored frame (and GET_STATUS, GET_PARAM) does not feed the watchdog
 *     (g_servo_link.feed_seq unchanged from the frame to its answer);
 *   - every command except KEEPALIVE and GET_STATUS is answered (README "CAN protocol"; an accepted
 *     UPLOAD step by its UPLOAD_INFO or segments);
 *   - the command stays finite and within the clamp: |host_hal_command_v()| <= cmd_limit_v (the
 *     largest limit the background held over the last FUZZ_LIMIT_TICKS ticks: a new limit reaches
 *     the interrupt at its next safe point), no non-finite hal_drive_set_command;
 *   - each tick's state change is one the table allows: prev -> next(prev, e) or
 *     prev -> next(next(prev, e), f) with e the event of the mode command in flight or an
 *     autonomous event (FAULT, HOST_LOST, STOPPED) and f an autonomous event.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board_host/host_hal.h"
#include "hal/hal_nvm.h"
#include "servo/app/can_codec.h"
#include "servo/app/servo.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "sim/plants.h"

#define FUZZ_MAX_FRAMES 64
#define FUZZ_ANSWER_TICKS 12
#define FUZZ_LIMIT_TICKS 4

static plant_t g_plant;
static float g_limits[FUZZ_LIMIT_TICKS];
static int g_limit_i;

#define FUZZ_CHECK(cond, ...)                                                   \
    do {                                                                        \
        if (!(cond)) {                                                          \
            fprintf(stderr, "fuzz_can_drive: invariant failed: %s: ", #cond);   \
            fprintf(stderr, __VA_ARGS__);                                       \
            fprintf(stderr, "\n");                                              \
            abort();                                                            \
        }                                                                       \
    } while (0)

static uint32_t fnv(uint32_t h, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    for (size_t i = 0; i < n; ++i) {
        h = (h ^ b[i]) * 16777619u;
    }
    return h;
}

/* The drive's whole state: interrupt, background, handover, NVM. */
static uint32_t drive_hash(void)
{
    uint32_t h = servo_test_state_hash();
    h = fnv(h, &g_servo_bg, sizeof g_servo_bg);
    h = fnv(h, &g_servo_link, sizeof g_servo_link);
    uint16_t w[64];
    const int32_t n = hal_nvm_size_words();
    for (int32_t o = 0; o < n; o += 64) {
        const int32_t k = (n - o < 64) ? n - o : 64;
        if (hal_nvm_read(o, w, k)) {
            h = fnv(h, w, (size_t)k * sizeof w[0]);
        }
    }
    return h;
}

static servo_state_t state_now(void)
{
    servo_status_t st;
    servo_get_status(&st);
    return st.state;
}

static int autonomous(servo_event_t e)
{
    return e == SERVO_EV_FAULT || e == SERVO_EV_HOST_LOST || e == SERVO_EV_STOPPED;
}

/* Adds to set (a bit per state) every state one autonomous event leads to, twice over. */
static unsigned autonomous_closure(unsigned set)
{
    for (int round = 0; round < 2; ++round) {
        unsigned add = 0;
        for (int s = 0; s < 8; ++s) {
            if ((set >> s) & 1u) {
                for (int e = 0; e < SERVO_EV_COUNT; ++e) {
                    if (autonomous((servo_event_t)e)) {
                        add |= 1u << servo_mode_next((servo_state_t)s, (servo_event_t)e);
                    }
                }
            }
        }
        set |= add;
    }
    return set;
}

/* One tick: the interrupt senses (faults: autonomous events), takes the command in flight (at most
 * one: the harness waits for each answer), then runs the monitors (faults, the stop at rest). */
static int transition_allowed(servo_state_t a, servo_state_t b, int cmd_ev)
{
    unsigned set = autonomous_closure(1u << a);
    if (cmd_ev >= 0) {
        unsigned after_cmd = set;
        for (int s = 0; s < 8; ++s) {
            if ((set >> s) & 1u) {
                after_cmd |= 1u << servo_mode_next((servo_state_t)s, (servo_event_t)cmd_ev);
            }
        }
        set = after_cmd;
    }
    set = autonomous_closure(set);
    return (set >> b) & 1u;
}

/* Frames the drive sent since the last drain: what answered the frame in flight. */
typedef struct {
    int replied;     /* a REPLY came */
    int reason;      /* its reason */
    int param_value; /* a PARAM_VALUE came */
    int heartbeat;   /* a HEARTBEAT came */
    int upload;      /* an UPLOAD_INFO or UPLOAD_SEG came: the answer of an accepted UPLOAD step */
} answer_t;

static void drain(answer_t *a)
{
    hal_can_frame_t f;
    while (host_hal_can_take(&f)) {
        FUZZ_CHECK(f.id <= 0x7FFu && f.dlc <= 8u, "sent id 0x%X dlc %u", (unsigned)f.id, (unsigned)f.dlc);
        for (int i = 0; i < 8; ++i) {
            FUZZ_CHECK(f.data[i] <= 0xFFu, "sent byte %d = %u", i, (unsigned)f.data[i]);
        }
        const uint32_t cmd = f.id & CAN_CODEC_CMD_MASK;
        if (cmd == CAN_CMD_REPLY && !a->replied) {
            can_reply_t r;
            can_codec_decode_reply(&f, &r);
            a->replied = 1;
            a->reason = (int)r.reason;
        } else if (cmd == CAN_CMD_PARAM_VALUE) {
            a->param_value = 1;
        } else if (cmd == CAN_CMD_HEARTBEAT) {
            a->heartbeat = 1;
        } else if (cmd == CAN_CMD_UPLOAD_INFO || cmd == CAN_CMD_UPLOAD_SEG) {
            a->upload = 1;
        }
    }
}

static void note_limit(void)
{
    g_limits[g_limit_i] = servo_get_params()->cmd_limit_v;
    g_limit_i = (g_limit_i + 1) % FUZZ_LIMIT_TICKS;
}

static void check_command(void)
{
    float lim = 0.0f;
    for (int i = 0; i < FUZZ_LIMIT_TICKS; ++i) {
        lim = (g_limits[i] > lim) ? g_limits[i] : lim;
    }
    const float u = host_hal_command_v();
    FUZZ_CHECK(isfinite(u) && fabsf(u) <= lim, "u = %g V, cmd_limit_v = %g V", (double)u, (double)lim);
    FUZZ_CHECK(host_hal_nonfinite_commands() == 0, "%d non-finite commands", (int)host_hal_nonfinite_commands());
}

/* One control tick as the host board runs it; answers collected into a (may be NULL). */
static void tick(int cmd_ev, answer_t *a)
{
    answer_t sink = {0, 0, 0, 0, 0};
    const servo_state_t before = state_now();
    servo_isr();
    const servo_state_t after = state_now();
    FUZZ_CHECK(transition_allowed(before, after, cmd_ev), "state %d -> %d (command event %d)", (int)before,
               (int)after, cmd_ev);
    check_command();
    host_hal_step_plant();
    servo_poll();
    note_limit();
    drain(a != NULL ? a : &sink);
}

/* The mode event a decoded command posts to the interrupt, or -1. */
static int mode_event(const hal_can_frame_t *f)
{
    can_cmd_t c;
    if (can_codec_decode(f, &c) != SERVO_OK) {
        return -1;
    }
    switch (c.cmd) {
    case CAN_CMD_ENABLE: return SERVO_EV_ENABLE;
    case CAN_CMD_DISABLE: return SERVO_EV_DISABLE;
    case CAN_CMD_CLEAR_FAULTS: return SERVO_EV_CLEAR_FAULTS;
    case CAN_CMD_SET_MODE: return SERVO_EV_HOLD + (int)c.mode - 1;
    case CAN_CMD_MOVE_TO: return SERVO_EV_MOVE;
    default: return -1;
    }
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    if (sim_plant_open("paper", &g_plant) != 0) {
        abort();
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sim_plant_open("paper", &g_plant); /* reset at rest */
    host_hal_nvm_erase();
    host_hal_reset(&g_plant, 0.0, 0.005, 100);
    servo_init();
    for (int i = 0; i < FUZZ_LIMIT_TICKS; ++i) {
        g_limits[i] = servo_get_params()->cmd_limit_v;
    }
    g_limit_i = 0;
    tick(-1, NULL);

    /* servo_poll with nothing received is idempotent: the premise of the hash comparisons. */
    {
        const uint32_t h0 = drive_hash();
        servo_poll();
        answer_t a = {0, 0, 0, 0, 0};
        drain(&a);
        FUZZ_CHECK(drive_hash() == h0, "an idle servo_poll changed the state");
    }

    size_t p = 0;
    for (int nf = 0; nf < FUZZ_MAX_FRAMES && p + 2 <= size; ++nf) {
        const uint8_t b0 = data[p++];
        const uint8_t b1 = data[p++];
        const uint16_t node = g_servo_bg.node;
        const uint32_t cmd = b0 & 0x1Fu;
        const unsigned where = b0 >> 5;
        hal_can_frame_t f;
        memset(&f, 0, sizeof f);
        if (where <= 5u) {
            f.id = ((uint32_t)node << 5) | cmd;
        } else if (where == 6u) {
            f.id = ((uint32_t)(node % 63u + 1u) << 5) | cmd;
        } else {
            uint32_t id = 0;
            if (p + 2 <= size) {
                id = (uint32_t)data[p] | ((uint32_t)data[p + 1] << 8);
                p += 2;
            }
            f.id = id & 0x7FFu;
        }
        f.dlc = b1 & 0x0Fu;
        const int gap = b1 >> 4;
        for (unsigned i = 0; i < 8u && i < f.dlc; ++i) {
            f.data[i] = (p < size) ? data[p++] : 0u;
        }
        const int ours = (f.id >> 5) == node;
        const can_codec_msg_t *m = can_codec_find(f.id & CAN_CODEC_CMD_MASK);
        const int drive_msg = m != NULL && m->dir == CAN_DIR_TO_HOST;
        const int fcmd = (int)(f.id & CAN_CODEC_CMD_MASK);
        const int expect_answer = ours && !drive_msg && fcmd != CAN_CMD_KEEPALIVE && fcmd != CAN_CMD_GET_STATUS;
        const int ev = ours ? mode_event(&f) : -1;

        /* Settle first: a configuration accepted just before is handed over by the next poll. */
        {
            answer_t idle = {0, 0, 0, 0, 0};
            servo_poll();
            drain(&idle);
        }
        const uint32_t h0 = drive_hash();
        const uint32_t feed0 = g_servo_link.feed_seq;
        (void)host_hal_can_inject(&f);
        servo_poll();
        answer_t a = {0, 0, 0, 0, 0};
        drain(&a);
        const int refused_at_once = a.replied && a.reason != 0;
        const int get_param_ok = ours && fcmd == CAN_CMD_GET_PARAM && a.param_value;
        const int ignored = !ours || drive_msg;
        if (refused_at_once || get_param_ok || ignored) { /* the rings are large: hash only when compared */
            const uint32_t h1 = drive_hash();
            if (getenv("FUZZ_DEBUG") != NULL) {
                fprintf(stderr, "frame %d: id 0x%03X dlc %u replied %d reason %d pv %d hash %08X -> %08X\n", nf,
                        (unsigned)f.id, (unsigned)f.dlc, a.replied, a.reason, a.param_value, h0, h1);
            }
            FUZZ_CHECK(h1 == h0, "frame 0x%03X dlc %u (replied %d, reason %d) changed the drive's state",
                       (unsigned)f.id, (unsigned)f.dlc, a.replied, a.reason);
            FUZZ_CHECK(!ignored || (!a.replied && !a.param_value), "ignored frame 0x%03X was answered",
                       (unsigned)f.id);
        }
        int t = 0;
        while (expect_answer && !a.replied && !a.param_value && !a.upload && t < FUZZ_ANSWER_TICKS) {
            tick(ev, &a);
            ++t;
        }
        FUZZ_CHECK(!expect_answer || a.replied || a.param_value || a.upload, "frame 0x%03X dlc %u not answered in %d ticks",
                   (unsigned)f.id, (unsigned)f.dlc, FUZZ_ANSWER_TICKS);
        const int accepted = (a.replied && a.reason == 0 && fcmd != CAN_CMD_ESTOP) ||
                             (fcmd == CAN_CMD_UPLOAD && a.upload && !a.replied) ||
                             (ours && !drive_msg && fcmd == CAN_CMD_KEEPALIVE && f.dlc == 8u);
        if (!accepted) {
            FUZZ_CHECK(g_servo_link.feed_seq == feed0, "frame 0x%03X dlc %u (reason %d) fed the watchdog",
                       (unsigned)f.id, (unsigned)f.dlc, a.reason);
        }
        for (int k = 0; k < gap; ++k) {
            tick(-1, NULL);
        }
    }
    return 0;
}
