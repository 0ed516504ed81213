# SPDX-License-Identifier: Apache-2.0
# guest-smoke.sh — runs inside the VM (busybox sh): the VM's own facilities.
set -u
rc=0
ip link show vcan0 | grep -q 'UP' && echo "ok   vcan0 is up" || { echo "FAIL vcan0 not up"; rc=1; }
# gpio-sim: a pull written from sysfs shows up as the line's value.
echo pull-up > $GPIO_SIM/sim_gpio2/pull
v=$(cat $GPIO_SIM/sim_gpio2/value)
[ "$v" = 1 ] && echo "ok   gpio-sim pull-up reads 1" || { echo "FAIL gpio-sim pull-up reads '$v'"; rc=1; }
echo pull-down > $GPIO_SIM/sim_gpio2/pull
vm_selftest vcan0 $GPIO_CHIP || rc=1
exit $rc
