# SPDX-License-Identifier: Apache-2.0
# guest-linux.sh — runs inside the VM: upright-linux --sim (the real
# firmware step, simulated vehicle) with telemetry on vcan0, decoded live by
# upright-canmon and recorded by candump; commands sent with cansend (frames
# built from the DBC by upright-canmon --encode) and cangen; then a
# data-ready-paced run in which a fault raised through gpio-sim must drop
# the motor enable line within one step.
set -u
rc=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; rc=1; }
kv() { sed -n "s/^$2=//p" "$1" | tail -n1; }   # kv FILE KEY
waitfor() { # waitfor FILE PATTERN TENTHS
    i=0
    while ! grep -q "$2" "$1" 2>/dev/null; do
        i=$((i + 1)); [ $i -gt $3 ] && return 1; sleep 0.1
    done
    return 0
}
cd /tmp
t() { echo "t=$(cut -d' ' -f1 /proc/uptime) s: $*"; }
t start
# The TCG VM on a shared host is no real-time machine: deadline supervision
# at its most tolerant (sup.deadline_miss_max = 1000, id 208), watchdog 2 s,
# data-ready timeout 1 s.
# Overruns are still counted and printed.
VMRT="--param 208=1000 --watchdog-ms 2000"

echo "== 1. balance, telemetry, canmon, commands, malformed burst"
candump -L vcan0 > candump.log & CD=$!
upright-canmon vcan0 --no-table --csv mon.csv --duration 30 > mon.out 2>&1 & MON=$!
sleep 0.3
upright-linux --sim --can vcan0 --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --log fw.csv \
    --duration 20 $VMRT > fw.out 2> fw.err & FW=$!
if waitfor fw.err BALANCING 60; then ok "upright-linux balancing: $(grep BALANCING fw.err)"; else fail "never balancing"; cat fw.err; fi
[ "$(cat $GPIO_SIM/sim_gpio0/value)" = 1 ] && ok "motor enable line high while balancing" || fail "enable line not high"
set_ok=$(upright-canmon --encode UPR_ParamReq ParamOp=2 ParamId=106 ParamValue=0.15 Counter=1)
get=$(upright-canmon --encode UPR_ParamReq ParamOp=1 ParamId=106 Counter=2)
set_bad=$(upright-canmon --encode UPR_ParamReq ParamOp=2 ParamId=106 ParamValue=5 Counter=3)
echo "cansend frames from the DBC: set $set_ok, get $get, out-of-range $set_bad"
# The same frames worked out by hand from tools/upright.dbc (UPR_ParamReq 0x103:
# ParamOp 0|4, Counter 4|4, ParamId 8|16, ParamKey 24|8, ParamValue 32|32 IEEE
# float, Intel; ParamKey = CRC-8/SAE-J1850 over 03 01 and the other 7 bytes).
[ "$set_ok" = 103#126A00CF9A99193E ] && [ "$get" = 103#216A004000000000 ] && [ "$set_bad" = 103#326A00B10000A040 ] \
    && ok "encoder output = the DBC layout worked out by hand" || fail "encoder output differs from the DBC layout"
t "cansend"
cansend vcan0 "$set_ok"; sleep 0.1
cansend vcan0 "$set_ok"; sleep 0.1   # the same frame again: a replay, refused (canmon: a duplicate, no gap)
cansend vcan0 "$get"; sleep 0.1
cansend vcan0 "$set_bad"; sleep 0.1
# Bursts of malformed frames: operator-stop id with a wrong key, arm requests with a wrong key.
cangen vcan0 -I 100 -L 2 -D 5A00 -n 200 -g 0
cangen vcan0 -I 101 -L 3 -D 010100 -n 100 -g 0
sleep 0.5
[ "$(grep 'step ' fw.err | tail -n1 | sed 's/.*: //')" = BALANCING ] && ok "300 frames with a wrong key changed nothing: still BALANCING" || fail "malformed frames changed the state: $(grep 'step ' fw.err | tail -n1)"
# A controller error frame as a CAN driver reports bus-off (CAN_ERR_FLAG | CAN_ERR_BUSOFF).
cansend vcan0 20000040#0000000000000000
sleep 0.2
# Operator stop written by hand from the DBC: UPR_CmdStop 0x100, StopKey 0xA5, Counter 0.
cansend vcan0 100#A500
waitfor fw.err STOPPED 20 || fail "no stop after the operator stop command"
kill -TERM $FW
t "wait"
wait $FW; fwrc=$?
kill $CD 2>/dev/null
# Let the monitor drain its socket: stop it once its CSV stops growing.
n0=-1; i=0
while [ $i -lt 30 ]; do n=$(wc -l < mon.csv); [ "$n" = "$n0" ] && break; n0=$n; sleep 0.3; i=$((i + 1)); done
kill -INT $MON; wait $MON
sed 's/^/  fw: /' fw.err fw.out
grep -E 'canmon: (frames|bad_length|vehicle_errors)' mon.out | sed 's/^/  /'
echo "  ids on the bus (candump):"; sed 's/.* \([0-9A-F]*\)#.*/\1/' candump.log | sort | uniq -c | sed 's/^/   /'
[ $fwrc = 0 ] && ok "upright-linux exited 0" || fail "upright-linux exit $fwrc"
[ "$(kv fw.out state)" = STOPPED ] && [ "$(kv fw.out stop_reason)" = operator ] && ok "operator stop over CAN: state STOPPED, reason operator" || fail "not stopped by the operator command"
[ "$(kv fw.out sim_max_abs_pitch_deg | cut -d. -f1)" -lt 5 ] && ok "balanced: max |pitch| $(kv fw.out sim_max_abs_pitch_deg) deg" || fail "pitch too large"
ref=$(kv fw.out tlm_refused)
[ "$ref" -ge 302 ] && ok "refused frames counted by the firmware: $ref (300 wrong keys + 1 replay + 1 out of range)" || fail "refused $ref < 302"
[ "$(cat $GPIO_SIM/sim_gpio0/value)" = 0 ] && ok "motor enable line low after the stop" || fail "enable line still high"
# Parameter protocol answers (UPR_ParamResp = base + 9 = 0x109): byte0 op|counter<<4, id LE, status, value LE float.
grep -qiE '109#[0-9A-F]26A0000' candump.log && ok "ParamResp: set ctl.lean_max=0.15 (LIVE) accepted while balancing" || fail "no OK answer to the set"
grep -qiE '109#[0-9A-F]16A00009A99193E' candump.log && ok "ParamResp: get ctl.lean_max = 0.15 (0x3E19999A)" || fail "get did not return 0.15"
grep -qiE '109#[0-9A-F]26A0002' candump.log && ok "ParamResp: set 5 refused with status RANGE" || fail "out-of-range set not refused"
[ "$(kv fw.out can_bus_off)" = 1 ] && [ "$(kv fw.out can_error_frames)" -ge 1 ] && ok "bus-off error frame reported by the HAL (bus_off 1, error frames $(kv fw.out can_error_frames))" || fail "bus-off not reported"
grep -qiE '115#000100' candump.log && ok "candump: UPR_Heartbeat carries firmware 0.1.0 (bytes 00 01 00)" || fail "no heartbeat 0.1.0 in candump"
grep -qiE '108#07' candump.log && ok "UPR_Error frames with reason BadKey on the bus" || fail "no UPR_Error BadKey frame"
grep -qiE '108#08[0-9A-F]{2}03' candump.log && ok "UPR_Error Replay for the repeated parameter set (OffendingId 3)" || fail "no UPR_Error Replay frame"
lost=$(sed -n 's/^canmon: frames=.* lost=\([0-9]*\) .*/\1/p' mon.out)
[ "$lost" = 0 ] && ok "canmon: no lost frames (counter gaps)" || fail "canmon lost=$lost"
t "vm_compare"
vm_compare mon.csv fw.csv 100 && ok "canmon decoded values match the firmware's own log" || fail "decoded values differ from the log"
# candump's log replays through canmon with the same frame count as live.
t "upright-canmon"
upright-canmon --replay candump.log --no-table > replay.out 2>&1
live=$(sed -n 's/^canmon: frames=\([0-9]*\) ours=\([0-9]*\).*/\2/p' mon.out)
rep=$(sed -n 's/^canmon: frames=\([0-9]*\) ours=\([0-9]*\).*/\2/p' replay.out)
[ -n "$live" ] && [ "$live" = "$rep" ] && ok "candump -L log replays: $rep frames of ours, as live" || fail "replay $rep vs live $live"

t "echo"
echo "== 2. data-ready pacing and the fault line (200 Hz, edges from gpio-sim)"
upright-linux --sim --rate 200 --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --drdy 4 --drdy-timeout-ms 1000 $VMRT \
    > fw2.out 2> fw2.err & FW=$!
sleep 0.3
vm_drdy_drive $GPIO_SIM 4 200 400 0 2 > drive.out; drc=$?
sleep 0.1
kill -TERM $FW; wait $FW
t "sed"
sed 's/^/  drive: /' drive.out
sed 's/^/  fw: /' fw2.err
grep -E '^(steps|rt_ticks|overruns|state|stop_reason)=' fw2.out | sed 's/^/  fw: /'
[ $drc = 0 ] && ok "fault raised through gpio-sim while balancing" || fail "drive tool failed"
s2o=$(kv drive.out steps_to_off)
[ -n "$s2o" ] && [ "$s2o" -ge 0 ] && [ "$s2o" -le 1 ] && ok "motor enable low within one step of the fault ($s2o step, $(kv drive.out off_after_us) us after the edge)" || fail "steps_to_off=$s2o"
[ "$(kv fw2.out stop_reason)" = motor_fault ] && ok "stop reason motor_fault" || fail "stop reason $(kv fw2.out stop_reason)"
edges=$(kv drive.out edges); ticks=$(kv fw2.out rt_ticks)
d=$((edges - ticks)); [ $d -lt 0 ] && d=$((-d))
[ $d -le 1 ] && ok "one step per data-ready edge: $edges edges, $ticks ticks" || fail "edges $edges vs ticks $ticks"
echo 0 > /dev/null; echo pull-down > $GPIO_SIM/sim_gpio2/pull
echo "== 3. operator stop button (active-low input through libgpiod)"
echo pull-up > $GPIO_SIM/sim_gpio3/pull   # released: line high
upright-linux --sim --rate 200 --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --gpio-active-low stop $VMRT \
    --duration 10 > fw3.out 2> fw3.err & FW=$!
if waitfor fw3.err BALANCING 60; then
    echo pull-down > $GPIO_SIM/sim_gpio3/pull   # pressed
    waitfor fw3.err STOPPED 20
fi
kill -TERM $FW 2>/dev/null; wait $FW
sed 's/^/  fw: /' fw3.err
[ "$(kv fw3.out state)" = STOPPED ] && [ "$(kv fw3.out stop_reason)" = operator ] && ok "stop button pressed: STOPPED, reason operator" || fail "stop button: $(kv fw3.out state) $(kv fw3.out stop_reason)"
[ "$(cat $GPIO_SIM/sim_gpio0/value)" = 0 ] && ok "motor enable line low" || fail "enable line high"

echo "== 4. hardware mode against i2c-stub (no ICM-20948 behind it): refuses to start"
i2c=""
for d in /sys/class/i2c-dev/*; do grep -q 'SMBus stub' $d/device/name 2>/dev/null && i2c=/dev/$(basename $d); done
upright-linux --gpio-chip $GPIO_CHIP --gpio-lines 0,1,2,3 --i2c "$i2c" --i2c-addr 0x68 --pwm-root /tmp/nopwm \
    --duration 1 > hw.out 2> hw.err; hwrc=$?
sed 's/^/  hw: /' hw.err
[ $hwrc = 1 ] && grep -q 'ICM-20948' hw.err && ok "no IMU: clear error, exit 1" || fail "hardware mode without IMU: exit $hwrc"
[ "$(cat $GPIO_SIM/sim_gpio0/value)" = 0 ] && ok "motor enable stayed low" || fail "enable line high"
t end
exit $rc
