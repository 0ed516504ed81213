# SPDX-License-Identifier: Apache-2.0
# guest-hal.sh — runs inside the VM: the hal/linux backend against the real
# kernel (SocketCAN on vcan0, gpio-sim through libgpiod v2, i2c-stub through
# i2c-dev, the real-time loop on deadlines and on data-ready edges).
set -u
rc=0
run() { echo "== test_hal_linux $*"; test_hal_linux "$@" || rc=1; }
run can-burst vcan0 5000
run can-errors vcan0
run can-filter vcan0
run gpio $GPIO_CHIP $GPIO_SIM
i2c=""
for d in /sys/class/i2c-dev/*; do
    grep -q 'SMBus stub' $d/device/name 2>/dev/null || grep -q 'SMBus stub' $d/name 2>/dev/null && i2c=/dev/$(basename $d)
done
[ -n "$i2c" ] && run i2c $i2c 0x68 || { echo "FAIL no i2c-stub adapter"; rc=1; }
run rt 500 1
run rt 200 1 $GPIO_CHIP $GPIO_SIM
run rt-nopriv 200 0.5
run wdog $GPIO_CHIP $GPIO_SIM
run pwm /tmp/pwmroot
exit $rc
