/* SPDX-License-Identifier: Apache-2.0 */
/* can_socket.c — hal_can_t on a SocketCAN raw socket (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include "hal_linux.h"

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

/* Bounded work per recv(): error frames are consumed, at most this many. */
#define CAN_RECV_MAX_SKIP 64

/* The receive buffer: SO_RCVBUFFORCE ignores rmem_max but needs
 * CAP_NET_ADMIN; SO_RCVBUF is capped at rmem_max. The kernel doubles the
 * value for bookkeeping. c->rcvbuf: what the socket has. */
static void set_rcvbuf(hal_linux_can_t *c, int fd, int rcvbuf_bytes)
{
    int want = rcvbuf_bytes > 0 ? rcvbuf_bytes : HAL_LINUX_CAN_RCVBUF_DEFAULT;
    if (rcvbuf_bytes == HAL_LINUX_CAN_RCVBUF_KERNEL) {
        want = 0; /* the kernel's default, as it is */
    } else if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0) {
        if (setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) != 0) {
            fprintf(stderr, "hal_linux_can_open: SO_RCVBUF: %s\n", strerror(errno));
        }
    }
    socklen_t sl = sizeof c->rcvbuf;
    if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &c->rcvbuf, &sl) != 0) {
        c->rcvbuf = 0;
    }
    if (c->rcvbuf < want) {
        fprintf(stderr,
                "hal_linux_can_open: warning: receive buffer %d bytes, %d requested "
                "(not root: raise net.core.rmem_max)\n",
                c->rcvbuf, want);
    }
}

hal_status_t hal_linux_can_open(hal_linux_can_t *c, const char *ifname, int rcvbuf_bytes, int recv_own)
{
    if (c == NULL || ifname == NULL || ifname[0] == '\0' || strlen(ifname) >= IFNAMSIZ ||
        (rcvbuf_bytes < 0 && rcvbuf_bytes != HAL_LINUX_CAN_RCVBUF_KERNEL)) {
        fprintf(stderr, "hal_linux_can_open: bad argument (interface name '%s')\n", ifname ? ifname : "(null)");
        return HAL_E_PARAM;
    }
    memset(c, 0, sizeof *c);
    c->fd = -1;
    unsigned int idx = if_nametoindex(ifname);
    if (idx == 0) {
        fprintf(stderr, "hal_linux_can_open: no CAN interface '%s': %s\n", ifname, strerror(errno));
        return HAL_E_NODEV;
    }
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        fprintf(stderr, "hal_linux_can_open: socket(PF_CAN): %s\n", strerror(errno));
        return errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT ? HAL_E_NODEV : HAL_E_IO;
    }
    can_err_mask_t err_mask = CAN_ERR_MASK; /* every error class */
    int one = 1;
    int own = recv_own ? 1 : 0;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0 ||
        setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0 ||
        setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) != 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0) {
        fprintf(stderr, "hal_linux_can_open: setsockopt: %s\n", strerror(errno));
        close(fd);
        return HAL_E_IO;
    }
    set_rcvbuf(c, fd, rcvbuf_bytes);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        fprintf(stderr, "hal_linux_can_open: bind %s: %s\n", ifname, strerror(errno));
        close(fd);
        return HAL_E_IO;
    }
    c->fd = fd;
    return HAL_OK;
}

_Static_assert(sizeof(hal_linux_can_filter_t) == sizeof(struct can_filter) &&
                   offsetof(hal_linux_can_filter_t, can_mask) == offsetof(struct can_filter, can_mask),
               "hal_linux_can_filter_t is struct can_filter");

int hal_linux_can_filter_table(const uint16_t *ids, uint32_t n, hal_linux_can_filter_t *out, uint32_t max)
{
    if (n > HAL_LINUX_CAN_FILTER_MAX || n > max || (n > 0u && (ids == NULL || out == NULL))) {
        return -1;
    }
    for (uint32_t i = 0; i < n; i++) {
        if (ids[i] > CAN_SFF_MASK) {
            return -1;
        }
    }
    for (uint32_t i = 0; i < n; i++) {
        out[i].can_id = ids[i];
        out[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    return (int)n;
}

hal_status_t hal_linux_can_set_filter(hal_linux_can_t *c, const uint16_t *ids, uint32_t n)
{
    struct can_filter f[HAL_LINUX_CAN_FILTER_MAX];
    hal_linux_can_filter_t t[HAL_LINUX_CAN_FILTER_MAX];
    if (c == NULL || c->fd < 0 || hal_linux_can_filter_table(ids, n, t, HAL_LINUX_CAN_FILTER_MAX) < 0) {
        fprintf(stderr, "hal_linux_can_set_filter: bad argument (%u ids)\n", (unsigned)n);
        return HAL_E_PARAM;
    }
    for (uint32_t i = 0; i < n; i++) {
        f[i].can_id = t[i].can_id;
        f[i].can_mask = t[i].can_mask;
    }
    /* optlen 0: no filter entry, nothing passes (linux/can/raw.c) */
    if (setsockopt(c->fd, SOL_CAN_RAW, CAN_RAW_FILTER, n > 0u ? f : NULL, (socklen_t)(n * sizeof f[0])) != 0) {
        fprintf(stderr, "hal_linux_can_set_filter: CAN_RAW_FILTER: %s\n", strerror(errno));
        return HAL_E_IO;
    }
    return HAL_OK;
}

void hal_linux_can_hal(hal_linux_can_t *c, hal_can_t *out)
{
    out->send = hal_linux_can_send;
    out->recv = hal_linux_can_recv;
    out->status = hal_linux_can_status;
    out->ctx = c;
}

void hal_linux_can_close(hal_linux_can_t *c)
{
    if (c != NULL && c->fd >= 0) {
        close(c->fd);
        c->fd = -1;
    }
}

hal_status_t hal_linux_can_send(void *ctx, const hal_can_frame_t *f)
{
    hal_linux_can_t *c = ctx;
    if (c == NULL || f == NULL || c->fd < 0 || f->len > 8) {
        return HAL_E_PARAM;
    }
    struct can_frame fr;
    memset(&fr, 0, sizeof fr);
    if (f->id & HAL_CAN_EFF) {
        uint32_t id = f->id & ~HAL_CAN_EFF;
        if (id > CAN_EFF_MASK) {
            return HAL_E_PARAM;
        }
        fr.can_id = id | CAN_EFF_FLAG;
    } else {
        if (f->id > CAN_SFF_MASK) {
            return HAL_E_PARAM;
        }
        fr.can_id = f->id;
    }
    fr.len = f->len;
    memcpy(fr.data, f->data, f->len);
    ssize_t n = send(c->fd, &fr, sizeof fr, MSG_DONTWAIT);
    if (n == (ssize_t)sizeof fr) {
        return HAL_OK;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
        c->tx_dropped++;
        return HAL_E_AGAIN;
    }
    if (n < 0 && (errno == ENETDOWN || errno == ENXIO)) {
        return HAL_E_BUS;
    }
    return HAL_E_IO;
}

/* Bus state from an error frame (linux/can/error.h). */
static void can_error_frame(hal_linux_can_t *c, const struct can_frame *fr)
{
    c->error_frames++;
    canid_t cls = fr->can_id & CAN_ERR_MASK;
    if (cls & CAN_ERR_BUSOFF) {
        c->bus_off = 1;
    }
    if (cls & CAN_ERR_RESTARTED) {
        c->bus_off = 0;
        c->error_passive = 0;
    }
    if (cls & CAN_ERR_CRTL) {
        uint8_t s = fr->data[1];
        if (s & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
            c->error_passive = 1;
        }
#ifdef CAN_ERR_CRTL_ACTIVE
        if (s == CAN_ERR_CRTL_ACTIVE) {
            c->error_passive = 0;
        }
#endif
    }
#ifdef CAN_ERR_CNT
    if (cls & CAN_ERR_CNT) {
        c->tec = fr->data[6];
        c->rec = fr->data[7];
    }
#else
    c->tec = fr->data[6];
    c->rec = fr->data[7];
#endif
}

hal_status_t hal_linux_can_recv_any(hal_linux_can_t *c, hal_linux_can_rx_t *rx)
{
    if (c == NULL || rx == NULL || c->fd < 0) {
        return HAL_E_PARAM;
    }
    memset(rx, 0, sizeof *rx);
    rx->t_us = -1;
    struct can_frame fr;
    char cbuf[CMSG_SPACE(sizeof(uint32_t)) + CMSG_SPACE(sizeof(struct timeval))];
    struct iovec iov = {.iov_base = &fr, .iov_len = sizeof fr};
    struct msghdr msg;
    ssize_t n;
    do {
        memset(&msg, 0, sizeof msg);
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = cbuf;
        msg.msg_controllen = sizeof cbuf;
        n = recvmsg(c->fd, &msg, MSG_DONTWAIT);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
            return HAL_E_AGAIN;
        }
        return errno == ENETDOWN ? HAL_E_BUS : HAL_E_IO;
    }
    for (struct cmsghdr *cm = CMSG_FIRSTHDR(&msg); cm != NULL; cm = CMSG_NXTHDR(&msg, cm)) {
        if (cm->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (cm->cmsg_type == SO_RXQ_OVFL && cm->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(cm), sizeof drops);
            c->rx_overflows = drops; /* the socket's cumulative drop count */
        } else if (cm->cmsg_type == SO_TIMESTAMP && cm->cmsg_len >= CMSG_LEN(sizeof(struct timeval))) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(cm), sizeof tv);
            rx->t_us = (int64_t)tv.tv_sec * 1000000 + (int64_t)tv.tv_usec;
        }
    }
    if ((size_t)n != sizeof fr || fr.len > 8) {
        rx->not_classic = 1; /* CAN FD (not enabled) or a short read */
        return HAL_OK;
    }
    if (fr.can_id & CAN_ERR_FLAG) {
        can_error_frame(c, &fr);
    }
    rx->can_id = fr.can_id;
    rx->len = fr.len;
    memcpy(rx->data, fr.data, fr.len);
    return HAL_OK;
}

hal_status_t hal_linux_can_recv(void *ctx, hal_can_frame_t *f)
{
    hal_linux_can_t *c = ctx;
    if (c == NULL || f == NULL || c->fd < 0) {
        return HAL_E_PARAM;
    }
    for (int k = 0; k < CAN_RECV_MAX_SKIP; k++) {
        hal_linux_can_rx_t rx;
        hal_status_t st = hal_linux_can_recv_any(c, &rx);
        if (st != HAL_OK) {
            return st;
        }
        if (rx.not_classic || (rx.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG))) {
            continue; /* error frames updated the status; remote frames carry no data for us */
        }
        f->id = (rx.can_id & CAN_EFF_FLAG) ? ((rx.can_id & CAN_EFF_MASK) | HAL_CAN_EFF) : (rx.can_id & CAN_SFF_MASK);
        f->len = rx.len;
        memset(f->data, 0, sizeof f->data);
        memcpy(f->data, rx.data, f->len);
        c->rx_frames++;
        return HAL_OK;
    }
    return HAL_E_AGAIN;
}

hal_status_t hal_linux_can_status(void *ctx, hal_can_status_t *st)
{
    hal_linux_can_t *c = ctx;
    if (c == NULL || st == NULL) {
        return HAL_E_PARAM;
    }
    /* SO_RXQ_OVFL tells the drops before each received frame; drops after
     * the last one are read now from the socket's counter (SO_MEMINFO). */
    if (c->fd >= 0) {
        uint32_t mi[SK_MEMINFO_VARS];
        socklen_t len = sizeof mi;
        memset(mi, 0, sizeof mi);
        if (getsockopt(c->fd, SOL_SOCKET, SO_MEMINFO, mi, &len) == 0 && len > SK_MEMINFO_DROPS * sizeof(uint32_t) &&
            mi[SK_MEMINFO_DROPS] > c->rx_overflows) {
            c->rx_overflows = mi[SK_MEMINFO_DROPS];
        }
    }
    st->bus_off = c->bus_off;
    st->error_passive = c->error_passive;
    st->tec = c->tec;
    st->rec = c->rec;
    st->rx_overflows = c->rx_overflows;
    st->tx_dropped = c->tx_dropped;
    st->error_frames = c->error_frames;
    return HAL_OK;
}
