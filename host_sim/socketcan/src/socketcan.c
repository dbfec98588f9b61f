/* SPDX-License-Identifier: MIT */
/* Linux SocketCAN raw sockets for the host programs: open with a kernel acceptance filter and
 * error frames, send, poll()-based receive, and the pure frame conversions. Host only. */
#define _GNU_SOURCE /* SOCK_CLOEXEC, clock_gettime, if_nametoindex under -std=c11 */
#include "sim/socketcan.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can/error.h>
#include <linux/can/raw.h>

/* Error classes the drive reports; CAN_ERR_BUSERROR is left out because it may flood the socket. */
#define SOCKETCAN_ERR_CLASSES (CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED)

static void socketcan_why(char *why, size_t why_len, const char *fmt, const char *iface, int err)
{
    if (why != NULL && why_len > 0) {
        snprintf(why, why_len, fmt, iface, strerror(err));
    }
}

socketcan_status_t socketcan_open(socketcan_t *s, const char *iface, uint32_t match, uint32_t mask,
                                  bool error_frames, char *why, size_t why_len)
{
    s->fd = -1;
    s->ifindex = 0;
    s->iface[0] = '\0';
    if (why != NULL && why_len > 0) {
        why[0] = '\0';
    }
    if (iface == NULL || iface[0] == '\0' || strlen(iface) >= IFNAMSIZ || strlen(iface) >= sizeof s->iface) {
        socketcan_why(why, why_len, "'%s': not a valid interface name (%s)", iface != NULL ? iface : "",
                      EINVAL);
        return SOCKETCAN_NO_IFACE;
    }
    /* The name first: a missing interface is the more useful message even without PF_CAN. */
    const unsigned idx = if_nametoindex(iface);
    if (idx == 0) {
        socketcan_why(why, why_len, "no CAN interface '%s' (%s)", iface, errno != 0 ? errno : ENODEV);
        return SOCKETCAN_NO_IFACE;
    }
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
            socketcan_why(why, why_len, "cannot open '%s': this kernel has no SocketCAN (PF_CAN: %s)", iface, e);
            return SOCKETCAN_NO_CAN;
        }
        socketcan_why(why, why_len, "cannot open '%s': socket(PF_CAN): %s", iface, e);
        return SOCKETCAN_ERROR;
    }
    s->fd = fd;
    /* Our own frames never come back to us; other sockets on this host still see them (loopback). */
    const int own = 0;
    const can_err_mask_t err_mask = error_frames ? (can_err_mask_t)SOCKETCAN_ERR_CLASSES : 0u;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0 ||
        !socketcan_set_filter(s, match, mask)) {
        const int e = errno;
        socketcan_why(why, why_len, "cannot configure a raw socket on '%s': %s", iface, e);
        socketcan_close(s);
        return SOCKETCAN_ERROR;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (const struct sockaddr *)&addr, sizeof addr) != 0) {
        const int e = errno;
        socketcan_close(s);
        if (e == ENODEV || e == ENXIO) {
            socketcan_why(why, why_len, "'%s' is not a CAN interface (%s)", iface, e);
            return SOCKETCAN_NO_IFACE;
        }
        socketcan_why(why, why_len, "cannot bind to '%s': %s", iface, e);
        return SOCKETCAN_ERROR;
    }
    s->ifindex = (int)idx;
    snprintf(s->iface, sizeof s->iface, "%s", iface);
    return SOCKETCAN_OK;
}

bool socketcan_set_filter(socketcan_t *s, uint32_t match, uint32_t mask)
{
    return socketcan_set_filters(s, &match, &mask, 1u);
}

bool socketcan_set_filters(socketcan_t *s, const uint32_t *match, const uint32_t *mask, size_t n)
{
    if (s->fd < 0) {
        errno = EBADF;
        return false;
    }
    if (n > SOCKETCAN_MAX_FILTERS) {
        errno = EINVAL;
        return false;
    }
    struct can_filter f[SOCKETCAN_MAX_FILTERS];
    for (size_t i = 0; i < n; ++i) {
        /* EFF and RTR in the mask with both clear in the id: standard data frames only, whatever mask. */
        f[i].can_id = match[i] & mask[i] & CAN_SFF_MASK;
        f[i].can_mask = (mask[i] & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    /* optlen 0 is the kernel's "no filter": the socket then receives no data frames. */
    return setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FILTER, n > 0 ? f : NULL, (socklen_t)(n * sizeof f[0])) == 0;
}

bool socketcan_send(socketcan_t *s, const hal_can_frame_t *frame)
{
    struct can_frame cf;
    if (!socketcan_encode(frame, &cf)) {
        errno = EINVAL;
        return false;
    }
    if (s->fd < 0) {
        errno = EBADF;
        return false;
    }
    /* MSG_DONTWAIT: a full queue must cost a dropped frame, never a blocked control tick. */
    ssize_t n;
    do {
        n = send(s->fd, &cf, sizeof cf, MSG_DONTWAIT);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
        return false;
    }
    if ((size_t)n != sizeof cf) {
        errno = EIO;
        return false;
    }
    return true;
}

static int64_t socketcan_now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000 + t.tv_nsec / 1000000;
}

socketcan_rx_t socketcan_recv(socketcan_t *s, hal_can_frame_t *frame, socketcan_err_t *err, int timeout_ms)
{
    if (s->fd < 0) {
        errno = EBADF;
        return SOCKETCAN_RX_FAIL;
    }
    const int64_t end_ms = socketcan_now_ms() + (timeout_ms > 0 ? timeout_ms : 0);
    for (;;) {
        int wait_ms = timeout_ms;
        if (timeout_ms > 0) {
            const int64_t left = end_ms - socketcan_now_ms();
            wait_ms = left > 0 ? (int)left : 0;
        }
        struct pollfd p = {s->fd, POLLIN, 0};
        const int r = poll(&p, 1, wait_ms);
        if (r < 0) {
            if (errno == EINTR) {
                return SOCKETCAN_RX_TIMEOUT; /* a signal ends the wait: the caller checks why */
            }
            return SOCKETCAN_RX_FAIL;
        }
        if (r == 0) {
            return SOCKETCAN_RX_TIMEOUT;
        }
        struct can_frame cf;
        const ssize_t n = recv(s->fd, &cf, sizeof cf, MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
                continue;
            }
            return SOCKETCAN_RX_FAIL;
        }
        if ((size_t)n != sizeof cf) {
            continue; /* not a classic frame (CAN FD is never enabled on this socket): skip it */
        }
        socketcan_err_t e_local;
        const socketcan_rx_t d = socketcan_decode(&cf, frame, err != NULL ? err : &e_local);
        if (d != SOCKETCAN_RX_FAIL) {
            return d;
        }
        /* A frame the drive never accepts (the filter keeps them out anyway): skip it, wait on. */
    }
}

void socketcan_close(socketcan_t *s)
{
    if (s->fd >= 0) {
        (void)close(s->fd);
    }
    s->fd = -1;
}

bool socketcan_encode(const hal_can_frame_t *in, struct can_frame *out)
{
    memset(out, 0, sizeof *out);
    if (in->id > CAN_SFF_MASK || in->dlc > CAN_MAX_DLEN) {
        return false;
    }
    for (uint16_t i = 0; i < in->dlc; ++i) {
        if (in->data[i] > 0xFFu) {
            return false;
        }
        out->data[i] = (__u8)in->data[i];
    }
    out->can_id = in->id;
    out->can_dlc = (__u8)in->dlc;
    return true;
}

socketcan_rx_t socketcan_decode(const struct can_frame *in, hal_can_frame_t *out, socketcan_err_t *err)
{
    if ((in->can_id & CAN_ERR_FLAG) != 0u) {
        if (err != NULL) {
            const uint32_t cls = in->can_id & CAN_ERR_MASK;
            memset(err, 0, sizeof *err);
            err->class_bits = cls;
            err->bus_off = (cls & CAN_ERR_BUSOFF) != 0u;
            err->error_passive =
                (cls & CAN_ERR_CRTL) != 0u && (in->data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0u;
            err->restarted = (cls & CAN_ERR_RESTARTED) != 0u;
        }
        return SOCKETCAN_RX_ERROR_FRAME;
    }
    if ((in->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u || in->can_dlc > CAN_MAX_DLEN) {
        return SOCKETCAN_RX_FAIL;
    }
    memset(out, 0, sizeof *out);
    out->id = in->can_id & CAN_SFF_MASK;
    out->dlc = in->can_dlc;
    for (uint16_t i = 0; i < out->dlc; ++i) {
        out->data[i] = in->data[i];
    }
    return SOCKETCAN_RX_FRAME;
}
