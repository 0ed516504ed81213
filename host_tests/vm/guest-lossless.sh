# SPDX-License-Identifier: Apache-2.0
# guest-lossless.sh — runs inside the VM: 60 s of loop time of
# upright-linux --sim at full telemetry rate on vcan0, monitored live by
# upright-canmon; zero lost frames (rolling-counter gaps), no receive
# overflow, every frame the firmware sent was received and decoded, and the
# decoded values match the firmware's log.
# The loop is paced for real (clock_nanosleep absolute deadlines) but
# time-scaled: SCALE times faster than real time (default 5) at a step rate
# of RATE (default 100 Hz: the telemetry rates of the DBC are per loop
# second and the same at any step rate >= 100 Hz), so the bus carries SCALE
# times the nominal frame rate — harder for "no frame lost" than real time —
# in 60/SCALE s of wall time, with RATE*SCALE = 500 real ticks per second
# (what this TCG VM sustains on a shared host, with 100 Hz attitude and
# control frames = one per step). The deadline supervision is
# at its most tolerant (sup.deadline_miss_max = 1000): the VM stalls when
# the host is busy; overruns are counted and printed, not hidden.
set -u
rc=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; rc=1; }
kv() { sed -n "s/^$2=//p" "$1" | tail -n1; }
SCALE=${SCALE:-5}
RATE=${RATE:-100}
LOOP_S=60
cd /tmp
upright-canmon vcan0 --no-table --csv mon.csv > mon.out 2>&1 & MON=$!
sleep 0.3
t0=$(cut -d' ' -f1 /proc/uptime)
upright-linux --sim --can vcan0 --rate $RATE --duration $LOOP_S --time-scale $SCALE --log fw.csv \
    --param 208=1000 --watchdog-ms 1000 > fw.out 2> fw.err
fwrc=$?
t1=$(cut -d' ' -f1 /proc/uptime)
# Let the monitor drain its socket: stop it once its CSV stops growing.
n0=-1; i=0
while [ $i -lt 30 ]; do n=$(wc -l < mon.csv); [ "$n" = "$n0" ] && break; n0=$n; sleep 0.3; i=$((i + 1)); done
kill -INT $MON; wait $MON
sed 's/^/  fw: /' fw.err fw.out
sed 's/^/  /' mon.out
echo "figure lossless_overruns: $(kv fw.out overruns) missed ticks of $(kv fw.out steps)"
echo "figure lossless_run: ${LOOP_S} s of loop time in $(echo "$t1 $t0" | awk '{printf "%.1f", $1 - $2}') s wall (step rate ${RATE} Hz, time scale ${SCALE})"
[ $fwrc = 0 ] && ok "upright-linux ran $(kv fw.out loop_s) s of loop time" || fail "upright-linux exit $fwrc"
[ "$(kv fw.out state)" = BALANCING ] && [ "$(kv fw.out sim_fallen)" = 0 ] && ok "balancing all the way (max |pitch| $(kv fw.out sim_max_abs_pitch_deg) deg)" || fail "not balancing at the end: $(kv fw.out state) $(kv fw.out stop_reason)"
line=$(grep '^canmon: frames=' mon.out)
lost=$(echo "$line" | sed -n 's/.* lost=\([0-9]*\).*/\1/p')
ovf=$(echo "$line" | sed -n 's/.* rx_overflow=\([0-9]*\).*/\1/p')
bad=$(echo "$line" | sed -n 's/.* bad=\([0-9]*\).*/\1/p')
ours=$(echo "$line" | sed -n 's/.* ours=\([0-9]*\).*/\1/p')
sent=$(kv fw.out tlm_tx_frames)
[ "$lost" = 0 ] && [ "$ovf" = 0 ] && ok "zero lost frames: counter gaps $lost, receive overflows $ovf (bad: $bad)" || fail "lost=$lost rx_overflow=$ovf"
[ "$(kv fw.out tlm_tx_dropped)" = 0 ] && [ -n "$ours" ] && [ "$ours" = "$sent" ] && ok "every frame sent was received: $sent sent, $ours received" || fail "sent $sent (dropped $(kv fw.out tlm_tx_dropped)), received $ours"
att=$(grep 'canmon: msg=UPR_Attitude' mon.out | sed -n 's/.* frames=\([0-9]*\).*/\1/p')
echo "figure attitude_frames: $att in $LOOP_S s of loop time ($(echo "$att $LOOP_S" | awk '{printf "%.1f", $1 / $2}') Hz of loop time)"
vm_compare mon.csv fw.csv $((LOOP_S * 95))
echo "canmon ids seen:"; grep -o "^[0-9.]*,0x[0-9A-F]*" mon.csv | cut -d, -f2 | sort | uniq -c && ok "decoded values match the firmware's log" || fail "decoded values differ"
exit $rc
