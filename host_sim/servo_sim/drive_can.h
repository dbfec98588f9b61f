/* SPDX-License-Identifier: MIT */
/**
 * @file drive_can.h
 * @brief servo_sim drive --can: the host board's two CAN queues moved to and from a SocketCAN
 *        raw socket, the control interrupt paced in wall-clock time (absolute deadlines), the
 *        node's kernel acceptance filter, error frames, and the one-line summary at exit.
 */
#ifndef SERVO_SIM_DRIVE_CAN_H
#define SERVO_SIM_DRIVE_CAN_H

#include <stddef.h>
#include <stdint.h>

#include "hal/hal_can.h"

/** Exit status when the socket fails during the run (opening failures exit with CLI_EXIT_USAGE). */
#define DRIVE_CAN_EXIT_SOCKET 1

/** One control tick of the drive: interrupt, trace, plant, background (k from 0, t_s = k / rate). */
typedef void (*drive_can_tick_fn)(int64_t k, double t_s, void *ctx);

typedef struct {
    int32_t rate_hz;                   /**< ticks per second of wall-clock time */
    int64_t ticks;                     /**< stop after this many ticks; 0: at SIGINT/SIGTERM only */
    const hal_can_frame_t *boot_frames;/**< injected before the first tick (--model); may be NULL */
    size_t n_boot;
    drive_can_tick_fn tick;
    void *ctx;
} drive_can_opts_t;

/**
 * Open iface (raw socket, error frames on, node 1's filter until drive_can_run sets the drive's).
 * On failure prints one line on stderr and exits with CLI_EXIT_USAGE (no such interface, no
 * PF_CAN in the kernel, any other failure to open).
 */
void drive_can_open(const char *iface);

/**
 * Run after servo_init: pace o->tick at o->rate_hz until o->ticks or a signal, moving frames
 * between the socket and the host board's queues. Prints "drive: ready ..." on stderr before
 * the first tick and "drive: ticks=... " at the end. Returns the exit status (0, or
 * DRIVE_CAN_EXIT_SOCKET); closes the socket.
 */
int drive_can_run(const drive_can_opts_t *o);

#endif /* SERVO_SIM_DRIVE_CAN_H */
