#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# test_trace_dir.sh FAULTS BIN2CSV — upright-faults --trace-dir (the input of
# tools/bench/qemu-faults-bench): one UPTI file per scenario holding what the
# firmware was given, and the refusals of a careless path.
set -u
F=$1; B=$2
d=$(mktemp -d) || exit 1
trap 'rm -rf "$d"' EXIT
fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }
"$F" --seed 7 --trace-dir "$d" drop_100 nan_each_axis > "$d/table.txt" 2>&1 && ok "two scenarios traced" ||
    bad "upright-faults --trace-dir exited $?: $(cat "$d/table.txt")"
for s in drop_100 nan_each_axis; do
    "$B" "$d/$s.upti" "$d/$s.csv" > /dev/null 2>&1 && ok "$s.upti is a valid UPTI file (CRC, count)" ||
        bad "$s.upti: upright-bin2csv refused it"
done
# the injected NaN reached the trace in the gyro/accelerometer columns; nothing else has one there
n_nan=$(awk -F, 'NR > 1 { for (i = 2; i <= 7; i++) if ($i ~ /nan/) { n++; break } } END { print n + 0 }' "$d/nan_each_axis.csv")
n_drop=$(awk -F, 'NR > 1 { for (i = 2; i <= 7; i++) if ($i ~ /nan/) { n++; break } } END { print n + 0 }' "$d/drop_100.csv")
[ "$n_nan" -gt 0 ] && [ "$n_drop" -eq 0 ] && ok "NaN samples: $n_nan in nan_each_axis, 0 in drop_100" ||
    bad "NaN samples: $n_nan in nan_each_axis, $n_drop in drop_100"
# 100 dropped samples are absent: one gap of at least 100 steps (0.2 s) between rows
gap=$(awk -F, 'NR > 2 && $1 - p >= 0.199 { n++ } { p = $1 } END { print n + 0 }' "$d/drop_100.csv")
[ "$gap" -eq 1 ] && ok "drop_100: one gap of >= 0.2 s" || bad "drop_100: $gap gaps of >= 0.2 s (want 1)"
# careless paths: nothing written, the right exit status
"$F" --trace-dir "$d/missing" drop_1 > /dev/null 2>&1; rc=$?
[ "$rc" -eq 1 ] && ok "a missing folder: exit 1" || bad "a missing folder: exit $rc (want 1)"
"$F" --trace-dir "$d/table.txt" drop_1 > /dev/null 2>&1; rc=$?
[ "$rc" -eq 1 ] && ok "a file as the folder: exit 1" || bad "a file as the folder: exit $rc (want 1)"
echo keep > "$d/target"
ln -s "$d/target" "$d/drop_1.upti"
"$F" --trace-dir "$d" drop_1 > /dev/null 2>&1; rc=$?
[ "$rc" -eq 2 ] && [ "$(cat "$d/target")" = keep ] && [ -L "$d/drop_1.upti" ] &&
    ok "a symlink where the trace goes: exit 2, the file it points to untouched" ||
    bad "a symlink where the trace goes: exit $rc, target '$(cat "$d/target")'"
"$F" --trace-dir "" drop_1 > /dev/null 2>&1; rc=$?
[ "$rc" -eq 2 ] && ok "an empty folder name: usage error" || bad "an empty folder name: exit $rc (want 2)"
[ -z "$(find "$d" -name '*.tmp-*')" ] && ok "no temporary file left" || bad "temporary files left: $(find "$d" -name '*.tmp-*')"
exit $fail
