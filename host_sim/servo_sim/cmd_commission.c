/* SPDX-License-Identifier: MIT */
/*
 * servo_sim commission (issue 18, part 5): servoctl's own commissioning (host_sim/servoctl,
 * commission.c) run in-process against the whole firmware on the host board and a simulated
 * plant: no CAN socket, the transport the servoctl tests use (a frame sent is injected into the
 * board's receive queue; a receive runs the drive's ticks until a frame comes out or the timeout
 * passes in simulated time). Prints the JSON report on stdout and writes --out FILE, the
 * parameter file `run --params` and `drive --params` take.
 *
 *   servo_sim commission --plant paper|pmslm [--axis NAME=VALUE]... [--rate HZ]
 *                        [--mm-per-count MM] --out FILE [servoctl commission's options]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board_host/host_hal.h"
#include "cli.h"
#include "commands.h"
#include "servo/app/can_codec.h"
#include "servo/app/servo.h"
#include "servoctl.h"
#include "sim/plants.h"

#define COMMISSION_ARGV_MAX 96

/* Frames a 1 Mbit/s bus carries in a second: a standard 8-byte frame is at most 135 bits with
 * worst-case stuffing (docs/can-protocol.md's upload figures), 7407 frames/s. */
#define SIM_BUS_FRAMES_PER_S 7407
/* What one background pass sends of an upload at most (servo_bg: 8 frames a poll). */
#define SIM_BUS_FRAMES_PER_POLL 8

typedef struct {
    int64_t tick_us;
    int32_t polls; /* background passes per tick: as many as the bus drains in a tick */
    hal_can_frame_t q[4096]; /* drive frames not yet read (a full block upload is 127 + a few) */
    int32_t head, count;
    int64_t dropped;
} sim_bus_t;

/* One drive tick: interrupt, plant, the background's passes until the next tick; its frames
 * queued for servoctl. A drive's background loop runs many passes between two ticks; here as many
 * as keep an upload at the bus's rate (one at 1 kHz and above, ten at 100 Hz), so the time an
 * upload takes in simulation is the time it takes on a 1 Mbit/s bus. */
static void sim_bus_tick(sim_bus_t *b)
{
    servo_isr();
    host_hal_step_plant();
    for (int32_t i = 0; i < b->polls; ++i) {
        servo_poll();
    }
    hal_can_frame_t f;
    while (host_hal_can_take(&f)) {
        if (b->count >= (int32_t)(sizeof b->q / sizeof b->q[0])) {
            b->dropped += 1; /* a host that does not read: the oldest stay, as in a socket's queue */
            continue;
        }
        b->q[(b->head + b->count) % (int32_t)(sizeof b->q / sizeof b->q[0])] = f;
        b->count += 1;
    }
}

static bool sim_bus_send(void *ctx, const hal_can_frame_t *frame)
{
    (void)ctx;
    return host_hal_can_inject(frame);
}

static int sim_bus_recv(void *ctx, hal_can_frame_t *frame, int timeout_ms)
{
    sim_bus_t *b = ctx;
    const int64_t ticks = ((int64_t)timeout_ms * 1000 + b->tick_us - 1) / b->tick_us;
    for (int64_t i = 0; b->count == 0 && i < ticks; ++i) {
        sim_bus_tick(b);
    }
    if (b->count == 0) {
        return 0;
    }
    *frame = b->q[b->head];
    b->head = (b->head + 1) % (int32_t)(sizeof b->q / sizeof b->q[0]);
    b->count -= 1;
    return 1;
}

static int64_t sim_bus_now(void *ctx)
{
    const sim_bus_t *b = ctx;
    return (int64_t)host_hal_ticks() * b->tick_us;
}

static int sim_bus_connect(void *ctx, const char *iface, uint16_t node, servoctl_io_t *io, FILE *err)
{
    (void)iface;
    (void)node;
    (void)err;
    io->ctx = ctx;
    io->send = sim_bus_send;
    io->recv = sim_bus_recv;
    io->now_us = sim_bus_now;
    return SERVOCTL_EXIT_OK;
}

static void commission_usage(FILE *f)
{
    fprintf(f, "usage: servo_sim commission --plant paper|pmslm [--axis NAME=VALUE]... [--rate HZ]\n"
               "                            [--mm-per-count MM] --out FILE [servoctl commission options]\n"
               "servoctl's commissioning in-process against the firmware on the host board: the\n"
               "excitation, the upload, the fit, the design, the verification run. --rate HZ sets the\n"
               "axis's (and so the drive's) control rate (pmslm: --axis ts_s=1/HZ). The JSON report on\n"
               "stdout, progress on stderr, FILE the parameters (`run --params`, `drive --params`).\n"
               "Options passed to `servoctl commission` (its --help lists them): --window --fe --amp\n"
               "--bit-s --bits --verify-amp --verify-freq --settle-periods --verify-periods --candidates\n"
               "--accept-max-mm --dry-run --no-save --report.\n");
}

int cmd_commission(int argc, char **argv)
{
    const char *plant_name = "paper";
    const char *out = NULL;
    double rate_hz = 0.0;
    double mm_per_count = 0.005;
    char *pass[COMMISSION_ARGV_MAX];
    int np = 0;
    static char rate_buf[64];
    pass[np++] = "servoctl";
    pass[np++] = "--timeout";
    pass[np++] = "2";
    pass[np++] = "commission";
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--plant") == 0) {
            plant_name = cli_value("commission", argc, argv, &i);
        } else if (strcmp(a, "--axis") == 0) {
            cli_axis("commission", cli_value("commission", argc, argv, &i));
        } else if (strcmp(a, "--rate") == 0) {
            rate_hz = cli_double("commission", a, cli_value("commission", argc, argv, &i));
            if (!(rate_hz >= 1.0 && rate_hz <= 40000.0)) {
                cli_fail("commission", "--rate must be within 1..40000 Hz");
            }
        } else if (strcmp(a, "--mm-per-count") == 0) {
            mm_per_count = cli_double("commission", a, cli_value("commission", argc, argv, &i));
            if (!(mm_per_count > 0.0)) {
                cli_fail("commission", "--mm-per-count must be > 0");
            }
        } else if (strcmp(a, "--out") == 0) {
            out = cli_value("commission", argc, argv, &i);
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            commission_usage(stdout);
            return 0;
        } else if (strcmp(a, "--rate-hz") == 0) {
            cli_fail("commission", "--rate-hz: give --rate (it sets the axis and the drive)");
        } else if (np < COMMISSION_ARGV_MAX - 4) {
            pass[np++] = argv[i]; /* servoctl commission's own: it checks them */
        } else {
            cli_fail("commission", "too many arguments");
        }
    }
    if (out == NULL) {
        commission_usage(stderr);
        cli_fail("commission", "--out FILE missing");
    }
    if (rate_hz > 0.0) {
        char ts[64];
        snprintf(ts, sizeof ts, "ts_s=%.17g", 1.0 / rate_hz);
        if (strcmp(plant_name, "pmslm") != 0) {
            cli_fail("commission", "--rate applies to the pmslm plant (the paper's is sampled at 100 Hz)");
        }
        cli_axis("commission", ts);
    }
    static plant_t plant;
    if (sim_plant_open(plant_name, &plant) != 0) {
        cli_fail("commission", "--plant: unknown plant '%s' (known: %s)", plant_name, sim_plant_names());
    }
    const int32_t nominal = (int32_t)lround(1.0 / plant.ts_s);
    snprintf(rate_buf, sizeof rate_buf, "%ld", (long)nominal);
    pass[np++] = "--rate-hz";
    pass[np++] = rate_buf;
    pass[np++] = "--out";
    pass[np++] = (char *)out;
    pass[np] = NULL;

    host_hal_reset(&plant, 0.0, mm_per_count, nominal);
    servo_init();
    static sim_bus_t bus;
    memset(&bus, 0, sizeof bus);
    bus.tick_us = (int64_t)llround(1e6 / (double)nominal);
    bus.polls = (int32_t)ceil((double)SIM_BUS_FRAMES_PER_S / (double)nominal / (double)SIM_BUS_FRAMES_PER_POLL);
    if (bus.polls < 1) {
        bus.polls = 1;
    }
    sim_bus_tick(&bus); /* the drive's first tick: its boot heartbeat */
    servoctl_env_t env;
    memset(&env, 0, sizeof env);
    env.connect = sim_bus_connect;
    env.ctx = &bus;
    env.out = stdout;
    env.err = stderr;
    env.in = stdin;
    const int rc = servoctl_main(np, pass, &env);
    fprintf(stderr, "commission: simulated %.1f s of the axis (%ld ticks at %ld Hz)\n",
            (double)host_hal_ticks() / (double)nominal, (long)host_hal_ticks(), (long)nominal);
    return rc;
}
