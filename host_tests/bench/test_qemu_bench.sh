#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# test_qemu_bench.sh ROOT — tools/bench/qemu-bench gives its "targets:"
# verdict only when every run gave figures that match the host: with
# fake-run-qemu standing in for QEMU, (1) all runs good: exit 0 and the
# worst case over the runs judged against the targets; (2) one run whose
# output differs from the host's, (3) one run that gives no figures: exit
# 1, the run named on stderr, no "targets:" line.
set -uo pipefail
root=$1
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test_qemu_bench: FAIL: $*"; exit 1; }
bench() { /usr/bin/python3 "$root/tools/bench/qemu-bench" --table-only --run-qemu "$here/fake-run-qemu" \
  > "$tmp/out" 2> "$tmp/err"; }

FAKE_BAD= bench || fail "all runs good, exit $?: $(cat "$tmp/out" "$tmp/err")"
cat "$tmp/out"
grep -q "^targets: fusion step <= 1500 instructions: worst case 1499 (worst mean 1250.5) PASS; firmware step <= 3000 instructions: worst case 2500 (worst mean 2000.0) PASS\$" \
  "$tmp/out" || fail "no targets verdict over the worst case: $(cat "$tmp/out")"

for mode in differs crash; do
  FAKE_BAD=07_rest FAKE_MODE=$mode bench; rc=$?
  cat "$tmp/out" "$tmp/err"
  [ $rc -eq 1 ] || fail "$mode: exit $rc, not 1"
  grep -q "^targets:" "$tmp/out" && fail "$mode: a targets verdict after a failed run"
  grep -q "^qemu-bench: FAIL: broad_07_rest_excerpt 9D" "$tmp/err" || fail "$mode: the failed run is not named"
  grep -q "^qemu-bench: 2 of [0-9]* runs failed: no targets verdict" "$tmp/err" || fail "$mode: no failure count"
done
echo "test_qemu_bench: ok"
