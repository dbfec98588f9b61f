/* SPDX-License-Identifier: MIT */
/**
 * @file servoctl.h
 * @brief servoctl's core: argument parsing and command execution against the drive's CAN
 *        protocol (can_codec.h) over an abstract transport, so the whole program runs in-process
 *        against the host board in the tests and on SocketCAN in main.c. Host only.
 *
 * Exit statuses: SERVOCTL_EXIT_OK 0 done, SERVOCTL_EXIT_REFUSED 1 refused by the drive (reason in
 * words), SERVOCTL_EXIT_USAGE 2 usage (nothing sent), SERVOCTL_EXIT_NO_ANSWER 3 no answer before
 * the timeout, no such interface, or a transport failure, SERVOCTL_EXIT_BAD_DATA 4 an upload whose
 * CRC does not match.
 */
#ifndef SERVOCTL_H
#define SERVOCTL_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "hal/hal_can.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SERVOCTL_EXIT_OK 0
#define SERVOCTL_EXIT_REFUSED 1
#define SERVOCTL_EXIT_USAGE 2
#define SERVOCTL_EXIT_NO_ANSWER 3
#define SERVOCTL_EXIT_BAD_DATA 4 /**< upload: the data fail their CRC (the drive was told: ABORT) */

#define SERVOCTL_DEFAULT_IFACE "can0"
#define SERVOCTL_DEFAULT_NODE 1
#define SERVOCTL_DEFAULT_TIMEOUT_S 1.0
#define SERVOCTL_KEEPALIVE_PERIOD_US 100000 /* 0.1 s: five per default host_timeout_s of the drive */

/** The transport: one bus, frames of the drive's node (and others, which the core ignores). */
typedef struct {
    void *ctx;
    /** Queue one frame; false when the transport refuses it. */
    bool (*send)(void *ctx, const hal_can_frame_t *frame);
    /** Wait up to timeout_ms (>= 0) for one frame: 1 frame, 0 nothing in time, -1 failure. */
    int (*recv)(void *ctx, hal_can_frame_t *frame, int timeout_ms);
    /** Monotonic time in microseconds (the transport's own clock: wall or simulated). */
    int64_t (*now_us)(void *ctx);
} servoctl_io_t;

/**
 * Bind io to iface for node: SERVOCTL_EXIT_OK, or SERVOCTL_EXIT_NO_ANSWER after printing one
 * message on err (no such interface, no CAN in the kernel).
 */
typedef int (*servoctl_connect_fn)(void *ctx, const char *iface, uint16_t node, servoctl_io_t *io, FILE *err);

/** Where servoctl_main reads and writes, and how it reaches the bus. */
typedef struct {
    servoctl_connect_fn connect;
    void (*disconnect)(void *ctx); /**< may be NULL */
    void *ctx;
    FILE *out;        /**< results (status lines, parameter values, "ok ...") */
    FILE *err;        /**< refusals, errors, the live log line */
    FILE *in;         /**< `script -` reads it */
    bool err_is_tty;  /**< the live one-line status of `log` (rewritten with \r) */
    /** Set by a signal handler (may be NULL): ends a log early (status 0), anything else with 3. */
    const volatile sig_atomic_t *interrupted;
} servoctl_env_t;

/**
 * The whole program: parse argv (argv[0] is the program name), validate every argument and
 * script line before anything is sent, connect, execute. Returns the exit status.
 */
int servoctl_main(int argc, char *const argv[], const servoctl_env_t *env);

/** The usage text (servoctl --help). */
void servoctl_usage(FILE *f);

/** Heartbeat state name ("HOLD"), "?" for an unknown state. */
const char *servoctl_state_name(uint16_t state);

/** Lower-case name of one heartbeat flag bit ("trk_ready"), "?" for others. */
const char *servoctl_flag_name(uint16_t bit);

#ifdef __cplusplus
}
#endif

#endif /* SERVOCTL_H */
