#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# test_store_cli.sh — upright-store: a block made with --set shows back the
# same values; bad arguments and dangerous outputs are refused with exit 2/1
# and a message naming the problem; nothing is written on a refusal.
# usage: test_store_cli.sh PATH/upright-store
B=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
rc=0
expect() { # expect STATUS PATTERN ARGS...
    want=$1; pat=$2; shift 2
    out=$("$B" "$@" 2>&1); got=$?
    if [ "$got" = "$want" ] && echo "$out" | grep -q -- "$pat"; then echo "ok   $* -> $got"; else
        echo "FAIL $* -> $got ($out)"; rc=1; fi
}
expect 0 "seq 7" image --set ctl.kp=950.25 --set sup.deadline_miss_max=9 --seq 7 -o "$T/s.bin"
expect 0 "ctl.kp = 950.25 N" show "$T/s.bin"
expect 0 "sup.deadline_miss_max = 9 ticks" show "$T/s.bin"
expect 0 "ok, copy A valid, copy B empty, in use A seq 7" show "$T/s.bin"
[ "$(stat -c %s "$T/s.bin")" = 8192 ] || { echo "FAIL file layout size"; rc=1; }
expect 0 "layout slot (4096 bytes)" image --layout slot -o "$T/slot.bin"
expect 0 "ok, copy A valid" show --layout slot "$T/slot.bin"
expect 0 "layout mcu (135168 bytes)" image --layout mcu -o "$T/mcu.bin"
expect 2 "not a finite number" image --set ctl.kp=nan -o "$T/x"
expect 2 "not a finite number" image --set ctl.kp=1e99 -o "$T/x"
expect 2 "out of range" image --set ctl.kp=1e9 -o "$T/x"
expect 2 "unknown parameter" image --set ctl.bogus=1 -o "$T/x"
expect 2 "NAME=VALUE" image --set ctl.kp -o "$T/x"
expect 2 "whole number" image --set sup.deadline_miss_max=2.5 -o "$T/x"
expect 2 "refused together" image --set sup.supply_min_v=900 -o "$T/x"
expect 2 "0..4294967295" image --seq -1 -o "$T/x"
expect 2 "not one of" image --layout bogus -o "$T/x"
expect 2 "needs a value" image -o
expect 2 "required" image
[ -e "$T/x" ] && { echo "FAIL a refused image wrote its output"; rc=1; }
mkfifo "$T/fifo"
expect 1 "not a regular file" image -o "$T/fifo"
[ -p "$T/fifo" ] || { echo "FAIL the FIFO was replaced"; rc=1; }
ln -s "$T/s.bin" "$T/link"
expect 1 "not a regular file" image -o "$T/link"
[ -L "$T/link" ] || { echo "FAIL the symlink was replaced"; rc=1; }
expect 1 "not a regular file" image -o "$T"
expect 1 "temporary file" image -o "$T/no/such/dir/x"
echo "text" > "$T/notes.txt"
expect 2 "not a parameter store" show "$T/notes.txt"
expect 1 "no such file" show "$T/none.bin"
# a store whose only copy is corrupted: exit 3, the defaults shown
cp "$T/s.bin" "$T/bad.bin"
printf '\001' | dd of="$T/bad.bin" bs=1 seek=40 conv=notrunc 2>/dev/null
expect 3 "invalid, copy A bad_crc" show "$T/bad.bin"
# a parameter file: applied, then --set over it; show's output is a parameter file that round-trips
printf '# test\nupright-params 1\nctl.kp = 947.5 N*m/rad\nsup.deadline_miss_max = 12 ticks\n' > "$T/p.txt"
expect 0 "seq 1" image --params "$T/p.txt" --set ctl.kd=101 -o "$T/p.bin"
expect 0 "ctl.kp = 947.5 N" show "$T/p.bin"
expect 0 "ctl.kd = 101 N" show "$T/p.bin"
"$B" show "$T/p.bin" > "$T/shown.txt"
expect 0 "seq 1" image --params "$T/shown.txt" -o "$T/p2.bin"
"$B" show "$T/p2.bin" | tail -n +2 > "$T/shown2.txt"
tail -n +2 "$T/shown.txt" | cmp -s - "$T/shown2.txt" || { echo "FAIL show -> image --params -> show differs"; rc=1; }
# the calibration is in the table: stored and shown like any parameter; its
# joint constraint (a matrix's determinant) refuses the file, an unknown cal. name its line
printf 'upright-params 1\ncal.gyr_bias_x = 0.01 rad/s\ncal.mag_soft_21 = -0.125\n' > "$T/cal.txt"
expect 0 "seq 1" image --params "$T/cal.txt" -o "$T/cal.bin"
expect 0 "cal.gyr_bias_x = 0.01 rad/s" show "$T/cal.bin"
expect 0 "cal.mag_soft_21 = -0.125" show "$T/cal.bin"
printf 'upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\ncal.acc_m_22 = 0.6\n' > "$T/caldet.txt"
expect 2 "refused together (Joint.cal.acc_m_conditioned)" image --params "$T/caldet.txt" -o "$T/x"
printf 'upright-params 1\ncal.acc_x = 0.01 m/s^2\n' > "$T/calx.txt"
expect 2 "calx.txt:2: cal.acc_x: not in the vehicle's parameter table" image --params "$T/calx.txt" -o "$T/x"
printf 'upright-params 1\nctl.kp = 947.5 rad\n' > "$T/unit.txt"
expect 2 "unit.txt:2: ctl.kp: unit 'rad', expected 'N\*m/rad'" image --params "$T/unit.txt" -o "$T/x"
printf 'upright-params 1\nsup.supply_min_v = 900 V\n' > "$T/joint.txt"
expect 2 "refused together" image --params "$T/joint.txt" -o "$T/x"
printf 'upright-params 1\nctl.kp = 1 N*m/rad\nctl.kp = 2 N*m/rad\n' > "$T/dup.txt"
expect 2 "dup.txt:3" image --params "$T/dup.txt" -o "$T/x"
expect 2 "No such file" image --params "$T/none.txt" -o "$T/x"
expect 2 "control character" image --params "$T/s.bin" -o "$T/x"
expect 2 "twice" image --params "$T/p.txt" --params "$T/p.txt" -o "$T/x"
[ -e "$T/x" ] && { echo "FAIL a refused image wrote its output"; rc=1; }
expect 2 "usage" bogus
expect 0 "usage" --help
exit $rc
