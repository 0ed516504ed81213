#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# test_cli.sh — upright-linux refuses bad command lines with exit 2 and a
# message naming the option (no hardware needed), and --sim balances.
# Nothing here depends on how fast the machine runs: the balancing run is
# unpaced (--time-scale 0: one simulated period per step, no deadline to
# miss); its watchdog (10 s of wall time between two steps) is only a hang
# guard. (It used to run 1.5 s against the wall clock and failed on a loaded
# machine.)
# usage: test_cli.sh PATH/upright-linux [PATH/upright-store]
B=$1
S=${2:-}
rc=0
expect() { # expect STATUS PATTERN ARGS...
    want=$1; pat=$2; shift 2
    out=$("$B" "$@" 2>&1); got=$?
    if [ "$got" = "$want" ] && echo "$out" | grep -q -- "$pat"; then echo "ok   $* -> $got"; else
        echo "FAIL $* -> $got ($out)"; rc=1; fi
}
expect 2 "50..2000" --sim --rate 5
expect 2 "50..2000" --sim --rate 20000
expect 2 "unknown option" --sim --bogus 1
expect 2 "needs a value" --sim --rate
expect 2 "multiple of 0x20" --sim --can-base 0x101
expect 2 "only with --sim" --time-scale 2 --gpio-chip /dev/x --i2c /dev/y
expect 2 "only with --sim" --time-scale 0 --gpio-chip /dev/x --i2c /dev/y
expect 2 "0 (unpaced) or 0.01..100" --sim --time-scale 0.001
expect 2 "0 (unpaced) or 0.01..100" --sim --time-scale -1
expect 2 "needs --gpio-chip" --sim --drdy 4
expect 2 "needs --gpio-chip and --i2c" --duration 1
expect 2 "4 offsets" --sim --gpio-lines 1,2,3
expect 2 "ID=VALUE" --sim --param 110
expect 2 "not one of" --sim --gpio-active-low enable,bogus
expect 2 "6 offsets" --sim --hall 5,6,7
expect 2 "6 offsets" --sim --hall 5,6,7,8,9,x
expect 2 "needs --gpio-chip" --sim --hall 5,6,7,8,9,10
expect 2 "not with --sim" --sim --gpio-chip /dev/x --hall 5,6,7,8,9,10
expect 2 "given twice" --gpio-chip /dev/x --i2c /dev/y --gpio-lines 0,1,2,3 --hall 3,6,7,8,9,10
expect 2 "given twice" --gpio-chip /dev/x --i2c /dev/y --hall 5,6,7,8,9,5
expect 2 "given twice" --gpio-chip /dev/x --i2c /dev/y --drdy 4 --hall 4,6,7,8,9,10
expect 2 "1..4096" --gpio-chip /dev/x --i2c /dev/y --hall 5,6,7,8,9,10 --hall-cpr 0
expect 2 "not one of left, right" --gpio-chip /dev/x --i2c /dev/y --hall 5,6,7,8,9,10 --hall-reverse up
expect 2 "only with --hall" --sim --hall-cpr 100
# (the watchdog starts before --param is applied: 10 s, so a slow machine does not turn the refusal into exit 3)
expect 1 "refused" --sim --priority 0 --duration 0.1 --param 110=5 --watchdog-ms 10000
expect 1 "No such file" --sim --priority 0 --gpio-chip /dev/nosuchchip --gpio-lines 0,1,2,3
expect 0 "state=BALANCING" --sim --time-scale 0 --priority 0 --no-mlock --duration 10 --quiet --watchdog-ms 10000
expect 0 "overruns=0" --sim --time-scale 0 --priority 0 --no-mlock --duration 10 --quiet --watchdog-ms 10000
expect 0 "sim_fallen=0" --sim --time-scale 0 --priority 0 --no-mlock --duration 10 --quiet --watchdog-ms 10000
expect 2 "needs a value" --sim --store
expect 1 "not a parameter store" --sim --priority 0 --duration 0.1 --store /etc/passwd
expect 1 "not a regular file" --sim --priority 0 --duration 0.1 --store /
expect 2 "No such file" --sim --priority 0 --duration 0.1 --params /nonexistent/params.txt
expect 2 "not a parameter file" --sim --priority 0 --duration 0.1 --params "$B"
# The calibration (cal.* rows of the parameter table) from a parameter file
# and from the store: a 0.1 m/s^2 accelerometer offset the simulated IMU does
# not have tilts the attitude the vehicle balances on by atan(0.1/9.81) =
# 0.58 deg; the uncalibrated run stays within 0.1 deg.
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
RUN="--sim --time-scale 0 --priority 0 --no-mlock --duration 2 --watchdog-ms 10000"
tilt() { "$B" $RUN "$@" 2>&1 | sed -n 's/^sim_max_abs_pitch_deg=//p'; }
printf 'upright-params 1\ncal.acc_offset_x = 0.1 m/s^2\n' > "$T/cal.txt"
expect 0 "cal.txt: 1 parameters" $RUN --params "$T/cal.txt"
printf 'upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\ncal.acc_m_22 = 0.6\n' > "$T/caldet.txt"
expect 2 "refused together (Joint.cal.acc_m_conditioned)" $RUN --params "$T/caldet.txt"
printf 'upright-params 1\ncal.acc_m_01 = 0.3\n' > "$T/calrange.txt"
expect 2 "calrange.txt:2: cal.acc_m_01: 0.3 outside -0.2..0.2" $RUN --params "$T/calrange.txt"
t0=$(tilt); t1=$(tilt --params "$T/cal.txt")
if [ -n "$S" ]; then
    "$S" image --params "$T/cal.txt" -o "$T/store.bin" > /dev/null || { echo "FAIL upright-store image"; rc=1; }
    expect 0 "store .*store.bin: ok (copy A valid" $RUN --store "$T/store.bin"
    t2=$(tilt --store "$T/store.bin")
else
    t2=$t1
fi
if awk -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN { exit !(a != "" && a < 0.1 && b > 0.4 && b < 0.8 && c == b) }'; then
    echo "ok   calibration applied: max |pitch| $t0 deg uncalibrated, $t1 from --params, $t2 from --store"
else
    echo "FAIL calibration: max |pitch| $t0 deg uncalibrated, $t1 from --params, $t2 from --store (want < 0.1, 0.4..0.8, the same)"
    rc=1
fi
# a log that cannot be written (disk full) is an error, not a silent exit 0 (found by tools/analyse: cert-err33-c)
if [ -w /dev/full ]; then
    expect 1 "write failed" --sim --time-scale 0 --priority 0 --no-mlock --duration 1 --quiet --watchdog-ms 10000 --log /dev/full
fi
expect 0 "usage" --help
exit $rc
