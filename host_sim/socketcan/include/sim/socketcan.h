/* SPDX-License-Identifier: MIT */
/**
 * @file socketcan.h
 * @brief Linux SocketCAN raw sockets for the host programs (servo_sim drive --can, servoctl):
 *        open an interface with a kernel acceptance filter and error frames, send and receive
 *        hal_can_frame_t, and the pure conversions between struct can_frame and hal_can_frame_t
 *        (testable without a CAN-capable kernel). Host only: not part of the firmware.
 */
#ifndef SIM_SOCKETCAN_H
#define SIM_SOCKETCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <linux/can.h>

#include "hal/hal_can.h"

#ifdef __cplusplus
extern "C" {
#endif

/** An open raw socket. */
typedef struct {
    int fd;           /**< -1 when closed */
    int ifindex;
    char iface[32];
} socketcan_t;

/** Outcome of socketcan_open. */
typedef enum {
    SOCKETCAN_OK = 0,
    SOCKETCAN_NO_IFACE = 1,  /**< no such interface (or not a CAN one) */
    SOCKETCAN_NO_CAN = 2,    /**< the kernel has no PF_CAN (socket() fails with EAFNOSUPPORT) */
    SOCKETCAN_ERROR = 3      /**< any other failure; see why */
} socketcan_status_t;

/** What one receive produced. */
typedef enum {
    SOCKETCAN_RX_FRAME = 1,    /**< a data frame in *frame */
    SOCKETCAN_RX_TIMEOUT = 0,  /**< nothing within the timeout */
    SOCKETCAN_RX_ERROR_FRAME = 2, /**< a controller error frame: see *err */
    SOCKETCAN_RX_FAIL = -1     /**< the socket failed (errno) */
} socketcan_rx_t;

/** Decoded error frame (linux/can/error.h classes). */
typedef struct {
    bool bus_off;       /**< CAN_ERR_BUSOFF */
    bool error_passive; /**< CAN_ERR_CRTL with a passive state */
    bool restarted;     /**< CAN_ERR_RESTARTED */
    uint32_t class_bits;/**< can_id & CAN_ERR_MASK as received */
} socketcan_err_t;

/**
 * Open iface with a kernel filter accepting ids with (id & mask) == (match & mask) (standard
 * frames only; mask 0 = everything) and, when error_frames, the controller's error frames
 * (bus-off, error passive, restarted). why (if not NULL) receives a one-line reason on failure.
 */
socketcan_status_t socketcan_open(socketcan_t *s, const char *iface, uint32_t match, uint32_t mask,
                                  bool error_frames, char *why, size_t why_len);

/** Change the kernel filter of an open socket (as socketcan_open's); false on failure (errno). */
bool socketcan_set_filter(socketcan_t *s, uint32_t match, uint32_t mask);

/** Most filters socketcan_set_filters takes. */
#define SOCKETCAN_MAX_FILTERS 8

/** Several filters at once: a frame passes when any one accepts it (n = 0: nothing passes;
 *  n > SOCKETCAN_MAX_FILTERS: false, EINVAL). Standard data frames only, as above. */
bool socketcan_set_filters(socketcan_t *s, const uint32_t *match, const uint32_t *mask, size_t n);

/** Send one classic standard frame; false when the kernel refuses (errno set; ENOBUFS: queue full). */
bool socketcan_send(socketcan_t *s, const hal_can_frame_t *frame);

/**
 * Wait up to timeout_ms (0: poll, < 0: forever) for one frame. Our own transmitted frames are not
 * looped back to this socket. err may be NULL when error frames were not requested. A signal
 * ends the wait early as SOCKETCAN_RX_TIMEOUT (the caller checks its own stop flag); frames the
 * drive never accepts (extended, remote, CAN FD) are skipped.
 */
socketcan_rx_t socketcan_recv(socketcan_t *s, hal_can_frame_t *frame, socketcan_err_t *err, int timeout_ms);

/** Close (idempotent). */
void socketcan_close(socketcan_t *s);

/* ---- pure conversions (no kernel needed) ---- */

/** Fill a struct can_frame from a hal frame; false when the hal frame is not a valid standard
 *  frame (id > 0x7FF, dlc > 8, a data byte > 255). */
bool socketcan_encode(const hal_can_frame_t *in, struct can_frame *out);

/** The reverse: SOCKETCAN_RX_FRAME for a standard data frame, SOCKETCAN_RX_ERROR_FRAME (err
 *  filled, may be NULL) for an error frame, SOCKETCAN_RX_FAIL for one the drive never accepts
 *  (extended, remote, len > 8). */
socketcan_rx_t socketcan_decode(const struct can_frame *in, hal_can_frame_t *out, socketcan_err_t *err);

#ifdef __cplusplus
}
#endif

#endif /* SIM_SOCKETCAN_H */
