#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# test_sim_cli.sh — upright-sim checks its numbers in full: a value that is
# not a number or out of range is refused (exit 2, the option named), never
# read as 0 or cast out of range (issue 11: --seed abc ran with seed 0,
# --duration 1e30 overflowed a float->int cast). Also: --seed N is used.
# usage: test_sim_cli.sh PATH/upright-sim
B=$1
rc=0
expect() { # expect STATUS PATTERN ARGS...
    want=$1; pat=$2; shift 2
    out=$("$B" "$@" 2>&1); got=$?
    if [ "$got" = "$want" ] && echo "$out" | grep -q -- "$pat"; then echo "ok   $* -> $got"; else
        echo "FAIL $* -> $got ($out)"; rc=1; fi
}
expect 2 "--seed 'abc': not a number" --seed abc
expect 2 "not a number" --seed -1
expect 2 "not a number" --seed 12x
expect 2 "out of range" --seed 18446744073709551616
expect 2 "--duration '1e30': out of range" --duration 1e30
expect 2 "not a number" --duration nan
expect 2 "out of range" --duration inf
expect 2 "out of range" --duration 0
expect 2 "out of range" --duration -2
expect 2 "not a number" --seeds 1.5
expect 2 "out of range" --seeds 0
expect 2 "not a number" --speed-model x
expect 2 "out of range" --speed-model 4
expect 2 "not a number" --steps 1e3
expect 2 "out of range" --steps 0
# the seed is used: two seeds differ, the same seed repeats
one=$("$B" --scenario still --source fused --seeds 1 --duration 2 --seed 7 2>&1 | sed -n 2p)
two=$("$B" --scenario still --source fused --seeds 1 --duration 2 --seed 8 2>&1 | sed -n 2p)
again=$("$B" --scenario still --source fused --seeds 1 --duration 2 --seed 7 2>&1 | sed -n 2p)
if [ -n "$one" ] && [ "$one" != "$two" ] && [ "$one" = "$again" ]; then echo "ok   --seed 7 / 8 differ, 7 repeats"; else
    echo "FAIL seeds: '$one' / '$two' / '$again'"; rc=1; fi
exit $rc
