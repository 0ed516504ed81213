# SPDX-License-Identifier: Apache-2.0
# guest-canmon-burst.sh — runs inside the VM (busybox sh), see vm-canmon-burst.
set -u
cd /test
. ./expect.sh
rc=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; rc=1; }
upright-canmon-static vcan0 --no-table --idle-exit 1 --duration 20 --csv /tmp/live.csv --to-trace /tmp/live_trace.csv \
    > /tmp/mon.out 2> /tmp/mon.err &
mon=$!
sleep 0.3
upright-canmon-static vcan0 --play ride_play.log --fast > /tmp/play.out || fail "play: $(cat /tmp/play.out)"
wait $mon || fail "monitor exit status"
cat /tmp/mon.err /tmp/play.out
grep -E '^canmon: (frames|bad_length)' /tmp/mon.out
kv() { sed -n "s/^canmon: .*\b$1=\([0-9]*\).*/\1/p" /tmp/mon.out | head -n1; }
[ "$(kv frames)" = "$FRAMES" ] && ok "all $FRAMES frames of the burst received" || fail "frames $(kv frames) != $FRAMES"
played=$(sed -n 's/^canmon: played=\([0-9]*\).*/\1/p' /tmp/play.out)
[ "$played" = "$FRAMES" ] && ok "--play sent the $FRAMES frames, none of the $JUNK_LINES bad lines" || fail "played $played != $FRAMES"
[ "$(kv rx_overflow)" = 0 ] && ok "no receive-queue overflow (SO_RXQ_OVFL)" || fail "rx_overflow $(kv rx_overflow)"
[ "$(kv lost)" = "$LOST" ] && ok "counter gaps counted exactly: $LOST" || fail "lost $(kv lost) != $LOST"
[ "$(kv bad)" = "$BAD" ] && ok "bad frames counted exactly: $BAD" || fail "bad $(kv bad) != $BAD"
[ "$(kv trace_rows)" = "$TRACE_ROWS" ] && ok "IMU trace rows: $TRACE_ROWS" || fail "trace_rows $(kv trace_rows) != $TRACE_ROWS"
m=$(cut -d, -f2- /tmp/live.csv | md5sum | cut -d' ' -f1)
[ "$m" = "$CSV_MD5" ] && ok "live decode == host replay decode, frame for frame" || fail "decoded CSV differs from the replay"
m=$(md5sum < /tmp/live_trace.csv | cut -d' ' -f1)
[ "$m" = "$TRACE_MD5" ] && ok "live IMU trace == replay trace" || fail "trace differs from the replay"
exit $rc
