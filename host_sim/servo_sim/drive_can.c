/* SPDX-License-Identifier: MIT */
/* servo_sim drive --can: the transport behind the host board's CAN queues. Each tick (absolute
 * CLOCK_MONOTONIC deadlines): received frames into host_hal_can_inject, the drive's tick, then
 * its transmit queue onto the socket. The drive code does not change. */
#define _GNU_SOURCE /* clock_nanosleep, sigaction under -std=c11 */
#include "drive_can.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "board_host/host_hal.h"
#include "cli.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
#include "sim/socketcan.h"

#define DRIVE_CAN_NS_PER_S 1000000000LL
#define DRIVE_CAN_RX_PER_TICK 256 /* a flood waits in the socket buffer rather than starving a tick */

static socketcan_t g_sock = {-1, 0, ""};
static volatile sig_atomic_t g_stop_signal;

static void drive_can_on_signal(int sig) { g_stop_signal = sig; }

void drive_can_open(const char *iface)
{
    char why[160];
    const socketcan_status_t st = socketcan_open(&g_sock, iface, 1u << CAN_CODEC_CMD_BITS, CAN_CODEC_NODE_MASK,
                                                 true, why, sizeof why);
    if (st != SOCKETCAN_OK) {
        cli_fail("drive", "--can: %s", why);
    }
}

static int64_t drive_can_now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * DRIVE_CAN_NS_PER_S + t.tv_nsec;
}

typedef struct {
    uint64_t ticks, overruns, rx, rx_dropped, tx, tx_dropped, err_frames;
    int64_t late_max_ns;
    double late_sq_sum_ns2;
    bool bus_off_seen;
    int tx_errno_reported; /* the last send errno printed: each new reason is said once */
    uint32_t filter_nodes[2];
    size_t n_filter;
} drive_can_stats_t;

/* The nodes the kernel lets through: the configured node and the node the heartbeat goes out
 * on (they differ only until the drive applies a new node_id); the host board filters exactly. */
static void drive_can_filter(drive_can_stats_t *s, uint32_t node_cfg, uint32_t node_hb)
{
    uint32_t nodes[2] = {node_cfg, node_hb};
    const size_t n = (node_cfg == node_hb) ? 1u : 2u;
    if (n == s->n_filter && nodes[0] == s->filter_nodes[0] && (n == 1u || nodes[1] == s->filter_nodes[1])) {
        return;
    }
    uint32_t match[2], mask[2];
    for (size_t i = 0; i < n; ++i) {
        match[i] = nodes[i] << CAN_CODEC_CMD_BITS;
        mask[i] = CAN_CODEC_NODE_MASK;
    }
    if (!socketcan_set_filters(&g_sock, match, mask, n)) {
        fprintf(stderr, "servo_sim drive: --can: cannot set the acceptance filter for node %u: %s\n",
                (unsigned)node_cfg, strerror(errno));
        return; /* the old filter stays; the next change tries again */
    }
    s->filter_nodes[0] = nodes[0];
    s->filter_nodes[1] = nodes[1];
    s->n_filter = n;
}

static void drive_can_error_frame(drive_can_stats_t *s, const socketcan_err_t *e, double t_s)
{
    s->err_frames += 1;
    fprintf(stderr, "servo_sim drive: error frame at %.3f s on %s: class 0x%03X%s%s%s\n", t_s, g_sock.iface,
            (unsigned)e->class_bits, e->bus_off ? " bus-off" : "", e->error_passive ? " error-passive" : "",
            e->restarted ? " restarted" : "");
    if (e->bus_off) {
        s->bus_off_seen = true;
        host_hal_set_bus_off(true); /* hal_can_bus_off: the heartbeat's BUS_OFF flag latches it */
    } else if (e->restarted) {
        host_hal_set_bus_off(false); /* the controller is back on the bus */
    }
}

/* Everything the socket holds (up to a bound), before the tick. false: the socket failed. */
static bool drive_can_receive(drive_can_stats_t *s, double t_s)
{
    for (int i = 0; i < DRIVE_CAN_RX_PER_TICK; ++i) {
        hal_can_frame_t f;
        socketcan_err_t e;
        const socketcan_rx_t r = socketcan_recv(&g_sock, &f, &e, 0);
        if (r == SOCKETCAN_RX_TIMEOUT) {
            return true;
        }
        if (r == SOCKETCAN_RX_FAIL) {
            fprintf(stderr, "servo_sim drive: --can: receive on %s failed: %s\n", g_sock.iface, strerror(errno));
            return false;
        }
        if (r == SOCKETCAN_RX_ERROR_FRAME) {
            drive_can_error_frame(s, &e, t_s);
            continue;
        }
        s->rx += 1;
        if (!host_hal_can_inject(&f)) {
            s->rx_dropped += 1; /* the drive's own filter (a node change in flight) or a full queue */
        }
    }
    return true;
}

/* The drive's transmit queue onto the socket; returns the node of the last heartbeat (or hb_node). */
static uint32_t drive_can_transmit(drive_can_stats_t *s, uint32_t hb_node)
{
    hal_can_frame_t f;
    while (host_hal_can_take(&f)) {
        if ((f.id & ~CAN_CODEC_NODE_MASK) == (uint32_t)CAN_CMD_HEARTBEAT) {
            hb_node = f.id >> CAN_CODEC_CMD_BITS;
        }
        if (socketcan_send(&g_sock, &f)) {
            s->tx += 1;
            continue;
        }
        s->tx_dropped += 1;
        if (errno != s->tx_errno_reported) {
            s->tx_errno_reported = errno;
            fprintf(stderr, "servo_sim drive: --can: send on %s failed (%s): frame dropped, counted at exit\n",
                    g_sock.iface, strerror(errno));
        }
    }
    return hb_node;
}

static void drive_can_summary(const drive_can_stats_t *s, const char *stop)
{
    const double rms_us = s->ticks > 0 ? sqrt(s->late_sq_sum_ns2 / (double)s->ticks) / 1e3 : 0.0;
    fprintf(stderr,
            "drive: ticks=%llu overruns=%llu late_max_us=%.1f late_rms_us=%.1f rx=%llu tx=%llu tx_dropped=%llu "
            "bus_off=%d rx_dropped=%llu err_frames=%llu stop=%s\n",
            (unsigned long long)s->ticks, (unsigned long long)s->overruns, (double)s->late_max_ns / 1e3, rms_us,
            (unsigned long long)s->rx, (unsigned long long)s->tx, (unsigned long long)s->tx_dropped,
            s->bus_off_seen ? 1 : 0, (unsigned long long)s->rx_dropped, (unsigned long long)s->err_frames, stop);
    fflush(stderr);
}

int drive_can_run(const drive_can_opts_t *o)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = drive_can_on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: the sleep returns EINTR and the loop sees the flag */
    g_stop_signal = 0;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);

    drive_can_stats_t s;
    memset(&s, 0, sizeof s);
    const uint32_t node0 = (uint32_t)servo_get_params()->node_id;
    uint32_t hb_node = node0;
    drive_can_filter(&s, node0, hb_node);
    for (size_t i = 0; i < o->n_boot; ++i) {
        (void)host_hal_can_inject(&o->boot_frames[i]);
    }
    const int64_t period_ns = (int64_t)llround(1e9 / (double)o->rate_hz);
    fprintf(stderr, "drive: ready iface=%s node=%u rate_hz=%d period_us=%.1f\n", g_sock.iface, (unsigned)node0,
            (int)o->rate_hz, (double)period_ns / 1e3);
    fflush(stderr);

    const char *stop = "duration";
    int status = 0;
    const int64_t t0_ns = drive_can_now_ns();
    for (int64_t k = 0; o->ticks == 0 || k < o->ticks; ++k) {
        if (k > INT32_MAX - 1) {
            fprintf(stderr, "servo_sim drive: the tick counter is full after %lld ticks: stopping\n", (long long)k);
            break;
        }
        const int64_t deadline_ns = t0_ns + k * period_ns;
        const struct timespec dl = {(time_t)(deadline_ns / DRIVE_CAN_NS_PER_S), (long)(deadline_ns % DRIVE_CAN_NS_PER_S)};
        int rc;
        while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &dl, NULL)) == EINTR && g_stop_signal == 0) {
        }
        if (g_stop_signal != 0) {
            stop = (g_stop_signal == SIGINT) ? "sigint" : "sigterm";
            break;
        }
        const int64_t late_ns = drive_can_now_ns() - deadline_ns;
        const int64_t late_pos_ns = late_ns > 0 ? late_ns : 0;
        s.ticks += 1;
        if (late_pos_ns > period_ns) {
            s.overruns += 1; /* started after the next tick's deadline: one interrupt lost on a board */
        }
        if (late_pos_ns > s.late_max_ns) {
            s.late_max_ns = late_pos_ns;
        }
        s.late_sq_sum_ns2 += (double)late_pos_ns * (double)late_pos_ns;
        const double t_s = (double)k / (double)o->rate_hz;
        if (!drive_can_receive(&s, t_s)) {
            stop = "error";
            status = DRIVE_CAN_EXIT_SOCKET;
            break;
        }
        o->tick(k, t_s, o->ctx);
        hb_node = drive_can_transmit(&s, hb_node);
        drive_can_filter(&s, (uint32_t)servo_get_params()->node_id, hb_node);
    }
    drive_can_summary(&s, stop);
    socketcan_close(&g_sock);
    return status;
}
