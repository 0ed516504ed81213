/* SPDX-License-Identifier: Apache-2.0 */
/*
 * vm_selftest.c — the first binary run inside the test VM: proves the VM
 * gives what the real-kernel tests need, with plain syscalls (no project
 * code): a raw SocketCAN socket on vcan0 that receives its own frames
 * (CAN_RAW_RECV_OWN_MSGS), and the gpio-sim chip's character device
 * answering the GPIO v2 uAPI (chip info, line info).
 * usage: vm_selftest IFNAME /dev/gpiochipN     exit 0 = all checks passed
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/gpio.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#define TCASE_LOG /* every check printed: the guest log is the record */
#include "../common/tcase.h"

static void can_check(const char *ifname)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    CHECK(s >= 0, "socket(PF_CAN, SOCK_RAW, CAN_RAW): %s", s >= 0 ? "open" : strerror(errno));
    if (s < 0) return;
    int one = 1;
    setsockopt(s, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof one);
    struct sockaddr_can a;
    memset(&a, 0, sizeof a);
    a.can_family = AF_CAN;
    a.can_ifindex = (int)if_nametoindex(ifname);
    CHECK(a.can_ifindex > 0, "interface %s exists", ifname);
    CHECK(bind(s, (struct sockaddr *)&a, sizeof a) == 0, "bind to %s", ifname);
    struct can_frame tx = {.can_id = 0x123, .len = 3, .data = {1, 2, 3}}, rx;
    CHECK(write(s, &tx, sizeof tx) == (ssize_t)sizeof tx, "send a frame");
    struct pollfd p = {.fd = s, .events = POLLIN};
    int n = poll(&p, 1, 1000);
    memset(&rx, 0, sizeof rx);
    ssize_t r = n > 0 ? read(s, &rx, sizeof rx) : -1;
    CHECK(r == (ssize_t)sizeof rx && rx.can_id == 0x123 && rx.len == 3 && rx.data[2] == 3,
          "own frame received back (id 0x%x len %u)", rx.can_id, rx.len);
    close(s);
}

static void gpio_check(const char *chip)
{
    int fd = open(chip, O_RDWR | O_CLOEXEC);
    CHECK(fd >= 0, "open %s: %s", chip, fd >= 0 ? "ok" : strerror(errno));
    if (fd < 0) return;
    struct gpiochip_info ci;
    memset(&ci, 0, sizeof ci);
    CHECK(ioctl(fd, GPIO_GET_CHIPINFO_IOCTL, &ci) == 0 && ci.lines == 16, "chip info: label '%s', %u lines", ci.label,
          ci.lines);
    struct gpio_v2_line_info li;
    memset(&li, 0, sizeof li);
    li.offset = 4;
    CHECK(ioctl(fd, GPIO_V2_GET_LINEINFO_IOCTL, &li) == 0 && strcmp(li.name, "imu_drdy") == 0, "line 4 is named '%s'",
          li.name);
    close(fd);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s IFNAME /dev/gpiochipN\n", argv[0]);
        return 2;
    }
    can_check(argv[1]);
    gpio_check(argv[2]);
    printf("vm_selftest: %d failure(s)\n", g_fail);
    return g_fail ? 1 : 0;
}
