# SPDX-License-Identifier: Apache-2.0
# guest-hall.sh — runs inside the VM: the hall-sensor odometry (hal/linux/
# hall_gpiod.c) on gpio-sim lines 5-10, driven at known edge rates.
set -u
rc=0
test_hall_linux $GPIO_CHIP $GPIO_SIM || rc=1
# upright-linux opens its --hall lines in hardware mode: a line beyond the
# chip is refused by the kernel through hal_linux_hall_open (exit 1, lines
# named); valid lines open, and start-up then stops at the missing IMU.
if command -v upright-linux >/dev/null; then
    out=$(upright-linux --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --hall 5,6,7,8,9,99 --i2c /dev/nosuch \
          --priority 0 --no-mlock --quiet 2>&1); st=$?
    if [ $st = 1 ] && echo "$out" | grep -q "hal_linux_hall_open: requesting lines 5,6,7,8,9,99"; then
        echo "ok   upright-linux --hall: a line beyond the chip refused"
    else echo "FAIL upright-linux --hall 5,6,7,8,9,99 -> $st: $out"; rc=1; fi
    out=$(upright-linux --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --hall 5,6,7,8,9,10 --i2c /dev/nosuch \
          --priority 0 --no-mlock --quiet 2>&1); st=$?
    if [ $st = 1 ] && ! echo "$out" | grep -q hal_linux_hall && echo "$out" | grep -q "/dev/nosuch"; then
        echo "ok   upright-linux --hall 5,6,7,8,9,10: lines open, stops at the missing IMU"
    else echo "FAIL upright-linux --hall 5,6,7,8,9,10 -> $st: $out"; rc=1; fi
else
    echo "FAIL upright-linux not in the image"; rc=1
fi
exit $rc
