/* SPDX-License-Identifier: MIT */
/* servoctl: the PC's tool for the drive on SocketCAN (see README, "servoctl"). The core is
 * servoctl.c, args.c, bus.c and commands.c; this file binds it to a raw socket (sim/socketcan.h) and the wall clock. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, isatty, fileno, sigaction with -std=c11 */

#include <signal.h>
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#include "servo/app/can_codec.h"
#include "servoctl.h"
#include "sim/socketcan.h"

static bool main_send(void *ctx, const hal_can_frame_t *frame) { return socketcan_send(ctx, frame); }

static int main_recv(void *ctx, hal_can_frame_t *frame, int timeout_ms)
{
    switch (socketcan_recv(ctx, frame, NULL, timeout_ms)) {
    case SOCKETCAN_RX_FRAME: return 1;
    case SOCKETCAN_RX_FAIL: return -1;
    default: return 0; /* timeout, a signal, or an error frame: the core re-checks its deadline */
    }
}

static int64_t main_now_us(void *ctx)
{
    (void)ctx;
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000 + (int64_t)t.tv_nsec / 1000;
}

static int main_connect(void *ctx, const char *iface, uint16_t node, servoctl_io_t *io, FILE *err)
{
    socketcan_t *s = ctx;
    char why[160];
    /* The kernel passes only our node's frames: other nodes' traffic never wakes us. */
    const socketcan_status_t st = socketcan_open(s, iface, (uint32_t)node << CAN_CODEC_CMD_BITS,
                                                 CAN_CODEC_NODE_MASK, false, why, sizeof why);
    if (st != SOCKETCAN_OK) {
        fprintf(err, "servoctl: %s\n", why);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    io->ctx = s;
    io->send = main_send;
    io->recv = main_recv;
    io->now_us = main_now_us;
    return SERVOCTL_EXIT_OK;
}

static void main_disconnect(void *ctx) { socketcan_close(ctx); }

static volatile sig_atomic_t g_main_interrupted;

static void main_on_signal(int sig)
{
    (void)sig;
    g_main_interrupted = 1;
}

int main(int argc, char **argv)
{
    /* No SA_RESTART: the signal ends the socket's wait, and the core stops (a log keeps its file). */
    struct sigaction sa = {0};
    sa.sa_handler = main_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    socketcan_t sock = {.fd = -1};
    const servoctl_env_t env = {main_connect, main_disconnect, &sock, stdout, stderr, stdin,
                                isatty(fileno(stderr)) != 0, &g_main_interrupted};
    return servoctl_main(argc, argv, &env);
}
