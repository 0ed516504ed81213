/* SPDX-License-Identifier: Apache-2.0 */
/*
 * candump.c — the candump -L log format (see candump.h).
 */
#define _GNU_SOURCE
#include "candump.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <linux/can.h>
#include <linux/can/error.h>

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

int candump_parse_line(const char *line, double *t, uint32_t *canid, uint8_t *len, uint8_t data[8])
{
    const char *p = line;
    while (*p == ' ' || *p == '\t') p++;
    if (*p != '(') return CANDUMP_MALFORMED;
    if (!(p[1] >= '0' && p[1] <= '9')) return CANDUMP_MALFORMED; /* no sign, blank, nan, inf, hex word */
    char *end;
    errno = 0;
    double ts = strtod(p + 1, &end);
    if (errno || end == p + 1 || *end != ')' || !(ts >= 0.0) || ts > CANDUMP_T_MAX) return CANDUMP_MALFORMED;
    p = end + 1;
    if (*p != ' ') return CANDUMP_MALFORMED;
    while (*p == ' ') p++;
    while (*p && *p != ' ') p++; /* interface name */
    while (*p == ' ') p++;
    const char *h = strchr(p, '#');
    if (!h) return CANDUMP_MALFORMED;
    size_t nid = (size_t)(h - p);
    if (nid != 3 && nid != 8) return CANDUMP_MALFORMED;
    uint32_t id = 0;
    for (size_t i = 0; i < nid; i++) {
        int v = hexval(p[i]);
        if (v < 0) return CANDUMP_MALFORMED;
        id = (id << 4) | (uint32_t)v;
    }
    if (nid == 3) {
        if (id > CAN_SFF_MASK) return CANDUMP_MALFORMED;
    } else if (id & CAN_ERR_FLAG) {
        id = (id & CAN_ERR_MASK) | CAN_ERR_FLAG;
    } else {
        if (id > CAN_EFF_MASK) return CANDUMP_MALFORMED;
        id |= CAN_EFF_FLAG;
    }
    p = h + 1;
    if (*p == '#') return CANDUMP_FD;
    uint8_t n = 0;
    uint8_t d[8] = {0};
    if (*p == 'R' || *p == 'r') {
        id |= CAN_RTR_FLAG;
        p++;
        if (*p >= '0' && *p <= '8') n = (uint8_t)(*p++ - '0');
    } else {
        while (hexval(p[0]) >= 0) {
            if (hexval(p[1]) < 0) return CANDUMP_MALFORMED;
            if (n >= 8) return CANDUMP_MALFORMED;
            d[n++] = (uint8_t)(hexval(p[0]) * 16 + hexval(p[1]));
            p += 2;
        }
    }
    while (*p == ' ' || *p == '\r' || *p == '\n' || *p == '\t') p++;
    if (*p) return CANDUMP_MALFORMED;
    *t = ts;
    *canid = id;
    *len = n;
    memcpy(data, d, sizeof d);
    return CANDUMP_OK;
}

int candump_format_line(char *buf, size_t n, double t, const char *ifname, uint32_t canid, uint8_t len,
                        const uint8_t *data)
{
    if (!(t >= 0.0 && t <= CANDUMP_T_MAX) || len > 8) return -1;
    long sec = (long)floor(t); /* 0 .. 1e11: fits a long */
    long usec = (long)llround((t - (double)sec) * 1e6);
    if (usec >= 1000000) {
        sec++;
        usec -= 1000000;
    }
    int k;
    if (canid & (CAN_EFF_FLAG | CAN_ERR_FLAG)) {
        k = snprintf(buf, n, "(%ld.%06ld) %s %08X#", sec, usec, ifname, canid & (CAN_EFF_MASK | CAN_ERR_FLAG));
    } else {
        k = snprintf(buf, n, "(%ld.%06ld) %s %03X#", sec, usec, ifname, canid & CAN_SFF_MASK);
    }
    if (k < 0 || (size_t)k >= n) return -1;
    size_t m = (size_t)k;
    if (canid & CAN_RTR_FLAG) {
        if (m + 3 > n) return -1;
        buf[m++] = 'R';
        if (len > 0) buf[m++] = (char)('0' + len); /* as candump prints a remote frame's DLC */
    } else {
        for (uint8_t i = 0; i < len; i++) {
            if (m + 3 > n) return -1;
            static const char hex[] = "0123456789ABCDEF";
            buf[m++] = hex[data[i] >> 4];
            buf[m++] = hex[data[i] & 15u];
        }
    }
    if (m + 2 > n) return -1;
    buf[m++] = '\n';
    buf[m] = '\0';
    return (int)m;
}

int candump_read_line(FILE *f, char *buf, size_t cap, size_t *len)
{
    size_t n = 0;
    int c, nul = 0, got = 0;
    while ((c = getc_unlocked(f)) != EOF) {
        got = 1;
        if (c == '\n') break;
        if (c == '\0') nul = 1;
        if (n + 1 < cap) buf[n] = (char)c;
        n++;
    }
    if (!got) return CANDUMP_LINE_EOF;
    if (n >= cap) {
        buf[cap - 1] = '\0';
        *len = cap - 1;
        return CANDUMP_LINE_LONG;
    }
    buf[n] = '\0';
    *len = n;
    return nul ? CANDUMP_LINE_NUL : CANDUMP_LINE_OK;
}
