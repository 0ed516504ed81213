# SPDX-License-Identifier: Apache-2.0
# guest-store.sh — runs inside the VM: the parameter store end to end over
# SocketCAN. upright-linux --sim --store (a missing file: empty store) on
# vcan0, disarmed; upright-canmon --upload sets a parameter file and stores
# it; a restart loads it (store ok) and answers the stored value over CAN;
# an upload while balancing sets but is refused the store (exit 1); a
# corrupted store file runs on the defaults held in FAULT, never balancing.
set -u
rc=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; rc=1; }
waitfor() { # waitfor FILE PATTERN TENTHS
    i=0
    while ! grep -q "$2" "$1" 2>/dev/null; do
        i=$((i + 1)); [ $i -gt $3 ] && return 1; sleep 0.1
    done
    return 0
}
cd /tmp
# tolerant deadline supervision and watchdog on the TCG VM (as guest-linux.sh)
VMRT="--param 208=1000 --watchdog-ms 2000"
printf 'upright-params 1\nctl.kp = 950.5 N*m/rad  # stored\nctl.lean_max = 0.15 rad\n' > params.txt

echo "== 1. disarmed: upload and store"
upright-linux --sim --no-arm --can vcan0 --store st.bin --duration 6 $VMRT > fw1.out 2> fw1.err & FW=$!
waitfor fw1.err "store st.bin: empty" 50 && ok "a missing store file is an empty store" || { fail "no empty-store line"; cat fw1.err; }
sleep 0.5
upright-canmon vcan0 --upload params.txt > up1.out 2>&1; r=$?
cat up1.out
[ $r = 0 ] && grep -q "2 parameter(s) set and stored (copy sequence 1)" up1.out && ok "uploaded and stored" || fail "upload (exit $r)"
[ "$(wc -c < st.bin 2>/dev/null)" = 8192 ] && ok "store file of both copies written" || fail "no 8192-byte store file"
kill -TERM $FW; wait $FW

echo "== 2. restart: the stored values in force; an upload while balancing is not stored"
upright-linux --sim --can vcan0 --store st.bin --duration 8 $VMRT > fw2.out 2> fw2.err & FW=$!
waitfor fw2.err "store st.bin: ok (copy A valid, copy B empty)" 50 && ok "store loaded at start" || { fail "store not loaded"; cat fw2.err; }
waitfor fw2.err BALANCING 60 && ok "balancing on the stored parameters" || fail "never balancing"
candump -L vcan0,109:7FF > resp.log & CD=$!
sleep 0.3
cansend vcan0 "$(upright-canmon --encode UPR_ParamReq ParamOp=1 ParamId=100)"
sleep 0.5
kill $CD
# UPR_ParamResp 0x109: ParamOp 1 | Counter, ParamId 100, status 0, value 950.5 = 0x446DA000 (Intel)
grep -q "109#.164000000A06D44" resp.log && ok "ctl.kp answered 950.5 over CAN" || { fail "ctl.kp not 950.5"; cat resp.log; }
upright-canmon vcan0 --upload params.txt > up2.out 2>&1; r=$?
cat up2.out
[ $r = 1 ] && grep -q "not stored" up2.out && ok "store refused while balancing (exit 1)" || fail "upload while balancing: exit $r"
kill -TERM $FW; wait $FW

echo "== 3. a corrupted store: defaults, FAULT, never balancing"
printf '\001' | dd of=st.bin bs=1 seek=40 conv=notrunc 2>/dev/null
upright-linux --sim --can vcan0 --store st.bin --duration 3 $VMRT > fw3.out 2> fw3.err
grep -q "store st.bin: invalid (copy A bad_crc" fw3.err && ok "corruption detected" || { fail "corruption not reported"; cat fw3.err; }
grep -q "state=FAULT" fw3.out && grep -q "stop_reason=params" fw3.out && grep -q "store=invalid" fw3.out \
    && ok "held in FAULT, stop reason params, store invalid" || { fail "not in FAULT/params"; cat fw3.out; }
grep -q BALANCING fw3.err && fail "balanced on invalid parameters" || ok "never balancing"
exit $rc
