#!/bin/sh
# SPDX-License-Identifier: MIT
# scenario.sh IFACE: the end-to-end SocketCAN session of issue 8 on a CAN interface that is up
# (vcan0 in the guest). Needs servo_sim, servoctl, cansend, candump, cangen on PATH and a POSIX
# sh with awk (busybox is enough). Prints one "GUEST ok|FAIL ..." line per check, the measured
# numbers as "GUEST NUMBERS ...", and last the verdict "GUEST RESULT PASS" or
# "GUEST RESULT FAIL <first failure> (+N more)".
#
#  1 refusals before any drive: servo_sim drive and servoctl on a missing interface
#  2 drive A on IFACE: a servoctl session (every command's exit status and key output), servoctl's
#    exit codes (refused 1, usage 2, no answer from another node 3), then the same by can-utils
#    (cansend commands, a candump -L capture checked for the drive's replies and heartbeats),
#    the watchdog without a host, a servoctl script session with waits longer than the
#    watchdog, a script that stops at its first refusal; then SIGTERM and its summary line
#  3 three drives tracking for 6 s: quiet; beside a plain CPU hog (the reference for sharing the
#    guest's one CPU); under a flood of another node's frames at full rate (cangen -g 0). The
#    flood's pacing (summary line) and tracking error (--csv) are checked against the quiet one.
#  5 (after 3) commissioning: servoctl commission of a pmslm drive with a 6 kg carriage from its
#    defaults, its report and parameter file, and the saved model read back
# shellcheck disable=SC2086  # $SC is servoctl with its options: split on purpose
IF=${1:-vcan0}
T=${TMPDIR:-/tmp}/scenario
rm -rf "$T"
mkdir -p "$T"
T0=$(cut -d' ' -f1 /proc/uptime 2>/dev/null || echo 0)
SC="servoctl --iface $IF --timeout 1"
NFAIL=0
FIRST=""

fail() {
  NFAIL=$((NFAIL + 1))
  [ -n "$FIRST" ] || FIRST="$*"
  echo "GUEST FAIL $*"
}
ok() { echo "GUEST ok $*"; }
oneline() { tr '\n' ' ' < "$1" | cut -c1-200; }

# run NAME RC CMD...: run CMD (stdout $T/out, stderr $T/err), check its exit status.
run() {
  name=$1 want=$2
  shift 2
  "$@" > "$T/out" 2> "$T/err"
  rc=$?
  if [ "$rc" -ne "$want" ]; then
    fail "$name: '$*' exit $rc, expected $want: $(oneline "$T/out") $(oneline "$T/err")"
    return 1
  fi
  ok "$name: exit $rc: $(oneline "$T/out")$(oneline "$T/err")"
  return 0
}
# has NAME ERE [FILE]: FILE (default the last stdout) matches ERE.
has() {
  f=${3:-$T/out}
  grep -Eq "$2" "$f" || { fail "$1: no /$2/ in: $(oneline "$f")"; return 1; }
  return 0
}
# num KEY FILE: the number after KEY= in FILE (first match).
num() { awk -v k="$1" '{ for (i = 1; i <= NF; i++) if (index($i, k "=") == 1) { print substr($i, length(k) + 2); exit } }' "$2"; }
# fcmp A OP B: float comparison by awk (OP one of < <= > >=).
fcmp() { awk -v a="$1" -v b="$3" -v op="$2" 'BEGIN { r = (op == "<") ? a < b : (op == "<=") ? a <= b : (op == ">") ? a > b : a >= b; exit !r }'; }

# wait_status NAME ERE SECONDS: poll servoctl status until it matches ERE.
wait_status() {
  i=0 n=$(awk -v s="$3" 'BEGIN { printf "%d", s * 5 }')
  while [ "$i" -lt "$n" ]; do
    $SC status > "$T/st" 2>&1 && grep -Eq "$2" "$T/st" && { ok "$1: $(oneline "$T/st")"; return 0; }
    sleep 0.2
    i=$((i + 1))
  done
  fail "$1: status never matched /$2/ within $3 s: $(oneline "$T/st")"
  return 1
}

# drive_start NAME ARGS...: servo_sim drive --can IFACE in the background, wait for its ready line.
drive_start() {
  dname=$1
  shift
  : > "$T/$dname.stderr"
  servo_sim drive --can "$IF" --duration 120 "$@" > "$T/$dname.stdout" 2> "$T/$dname.stderr" &
  DRIVE=$!
  i=0
  while [ "$i" -lt 100 ]; do
    grep -q '^drive: ready' "$T/$dname.stderr" && { ok "$dname: $(grep '^drive: ready' "$T/$dname.stderr")"; return 0; }
    kill -0 "$DRIVE" 2>/dev/null || break
    sleep 0.1
    i=$((i + 1))
  done
  fail "$dname: servo_sim drive --can $IF not ready: $(oneline "$T/$dname.stderr")"
  return 1
}
# drive_stop NAME: SIGTERM, wait, check the summary line; sets SUMMARY.
drive_stop() {
  kill -TERM "$DRIVE" 2>/dev/null
  i=0
  while kill -0 "$DRIVE" 2>/dev/null && [ "$i" -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
  if kill -0 "$DRIVE" 2>/dev/null; then
    kill -KILL "$DRIVE" 2>/dev/null
    fail "$1: servo_sim drive still running 5 s after SIGTERM"
  fi
  wait "$DRIVE"
  drc=$?
  SUMMARY=$(grep '^drive: ticks=' "$T/$1.stderr" | tail -n 1)
  echo "GUEST NUMBERS $1 $SUMMARY"
  [ "$drc" -eq 0 ] || fail "$1: servo_sim drive exit $drc after SIGTERM: $(oneline "$T/$1.stderr")"
  case "$SUMMARY" in
    *stop=sigterm*) ;;
    *) fail "$1: no summary line ending in stop=sigterm: $(oneline "$T/$1.stderr")" ;;
  esac
  echo "$SUMMARY" > "$T/$1.summary"
  [ "$(num tx_dropped "$T/$1.summary")" = 0 ] || fail "$1: frames dropped: $SUMMARY"
  [ "$(num bus_off "$T/$1.summary")" = 0 ] || fail "$1: bus-off on $IF: $SUMMARY"
}

echo "GUEST scenario on $IF: $(ip -o link show "$IF" | cut -c1-100)"

# ---- 1 refusals without a drive ------------------------------------------------------------
run nosuch.drive 2 servo_sim drive --can nosuch0 --duration 1
run nosuch.servoctl 3 servoctl --iface nosuch0 status
run nodrive.servoctl 3 servoctl --iface "$IF" --timeout 0.3 status

# ---- 2 drive A: servoctl, can-utils, script ------------------------------------------------
if drive_start A; then
  run A.status 0 $SC status && has A.status '^state=DISABLED faults=none'
  # Plenty of time between one-shot commands from this shell (the script session below runs
  # with the default 0.5 s watchdog).
  run A.set 0 $SC set host_timeout_s 5
  run A.get 0 $SC get host_timeout_s && has A.get '^host_timeout_s=5$'
  run A.enable 0 $SC enable && has A.enable 'ok state=HOLD'
  run A.move 0 $SC move 10 && has A.move 'ok state=POSITIONING'
  wait_status A.move_done 'move_done.* pos_mm=(9\.9[5-9]|10\.0[0-4])' 4
  run A.refused 1 $SC move 500 && has A.refused 'refused' "$T/err"
  run A.other_node 3 servoctl --iface "$IF" --node 5 --timeout 0.3 status
  run A.other_node_cmd 3 servoctl --iface "$IF" --node 5 --timeout 0.3 enable
  run A.usage 2 $SC frobnicate
  run A.usage_args 2 $SC move
  run A.track 0 $SC track 2 1 && has A.track 'ok state=TRACKING'
  sleep 1.5
  if run A.track_status 0 $SC status && has A.track_status '^state=TRACKING faults=none'; then
    e=$(num err_mm "$T/out")
    e=${e#-}
    fcmp "${e:-99}" '<' 0.5 || fail "A.track_status: |err_mm| = $e mm while tracking 2 mm at 1 Hz"
  fi
  run A.gains 0 $SC gains 0.8 0.005 0.01 && has A.gains '^ok'
  run A.gains_refused 1 $SC gains 1.5 0.005 0.01
  run A.get_rho 0 $SC get rho && has A.get_rho '^rho=(0\.8|0\.7999999)'
  run A.set_eps 0 $SC set eps_mm 0.006
  run A.get_eps 0 $SC get eps_mm && has A.get_eps '^eps_mm=0\.006'
  run A.log 0 $SC log 1 "$T/log.csv" && has A.log '^ok frames=[1-9]'
  run A.hold 0 $SC hold && has A.hold 'ok state=(HOLD|STOPPING)'
  run A.estop 0 $SC estop
  wait_status A.estop_status '^state=FAULT faults=[a-z_,]*estop' 2
  run A.clear 0 $SC clear && has A.clear 'ok state=DISABLED'
  run A.enable2 0 $SC enable && has A.enable2 'ok state=HOLD'
  run A.disable 0 $SC disable
  wait_status A.disabled '^state=DISABLED faults=none' 3
  run A.save 0 $SC save
  run A.restore 0 $SC restore
  run A.get_saved 0 $SC get eps_mm && has A.get_saved '^eps_mm=0\.006'

  # -- the same by can-utils: node 1's IDs are 0x020 | cmd; REPLY 0x031 = cmd, reason, detail, state
  candump -L "$IF" > "$T/cap.log" 2> "$T/candump.err" &
  CD=$!
  sleep 0.5
  cansend "$IF" 022#0000000000000000   # ENABLE
  sleep 0.2
  cansend "$IF" 025#0000A04000000000   # MOVE_TO 5.0 mm
  sleep 1.5
  cansend "$IF" 030#0000000000000000   # GET_STATUS
  sleep 0.2
  cansend "$IF" 026#000000400000803F   # SET_TRACKING amp 2 mm, 1 Hz
  sleep 0.2
  cansend "$IF" 024#0300000000000000   # SET_MODE 3 (tracking)
  sleep 0.2
  cansend "$IF" 029#0200000000000000   # GET_PARAM 2 (rho)
  sleep 0.2
  cansend "$IF" 02A#0200000000000040   # SET_PARAM rho = 2.0: refused
  sleep 0.2
  cansend "$IF" 03F#0000000000000000   # unused command 0x1F: refused
  sleep 0.2
  cansend "$IF" 0A2#0000000000000000   # ENABLE for node 5: not ours, no answer
  sleep 0.2
  cansend "$IF" 023#0000000000000000   # DISABLE
  sleep 0.5
  kill "$CD"
  wait "$CD" 2>/dev/null
  # expect NAME SENT_ERE REPLY_ERE: a frame matching REPLY_ERE follows the one matching SENT_ERE.
  expect() {
    if awk -v s="$2" -v r="$3" '!seen && $3 ~ s { seen = 1; next } seen && $3 ~ r { found = 1; exit } END { exit !found }' "$T/cap.log"; then
      ok "$1: $(awk -v s="$2" -v r="$3" '!seen && $3 ~ s { seen = 1; next } seen && $3 ~ r { print $3; exit }' "$T/cap.log")"
    else
      fail "$1: no frame /$3/ after /$2/ in the candump -L capture"
    fi
  }
  nfail0=$NFAIL
  frames=$(wc -l < "$T/cap.log")
  if [ "$frames" -lt 10 ]; then
    fail "candump: $frames frames captured: $(oneline "$T/candump.err")"
  fi
  expect cu.enable '^022#' '^031#0200000001'          # ENABLE accepted, HOLD
  expect cu.move '^025#' '^031#0500000002'            # MOVE_TO accepted, POSITIONING
  expect cu.status '^030#' '^020#'                    # GET_STATUS: a heartbeat
  expect cu.tracking '^026#' '^031#060000'            # SET_TRACKING accepted
  expect cu.mode '^024#' '^031#0400000003'            # SET_MODE 3 accepted, TRACKING
  expect cu.get_param '^029#' '^02B#02000000C[CD]CC4C3F' # PARAM_VALUE rho = 0.8 (f32; SET_GAINS quantises to 1e-4)
  expect cu.set_refused '^02A#' '^031#0A(0[1-9A-F]|[1-9A-F][0-9A-F])0200' # refused, detail = index 2
  expect cu.unknown '^03F#' '^031#1F0F'               # SERVO_E_UNKNOWN (15)
  expect cu.disable '^023#' '^031#0300'               # DISABLE accepted
  expect cu.telemetry '^024#' '^032#'                 # TELEM_POS while tracking
  if awk '$3 ~ /^0A2#/ { s = 1; next } s && $3 ~ /^031#02/ { bad = 1 } $3 ~ /^023#/ { exit } END { exit !bad }' "$T/cap.log"; then
    fail "cu.other_node: the drive answered node 5's ENABLE"
  else
    ok "cu.other_node: no answer to node 5's ENABLE"
  fi
  if [ "$NFAIL" -ne "$nfail0" ]; then   # what was seen, without the cyclic frames
    awk '$3 !~ /^0(20|2F|3[2-5])#/ { print "GUEST capture " $0 }' "$T/cap.log" | head -n 40
  fi
  span=$(awk 'NR == 1 { gsub(/[()]/, "", $1); a = $1 } { gsub(/[()]/, "", $1); b = $1 } END { printf "%.2f", b - a }' "$T/cap.log")
  hb=$(awk '$3 ~ /^020#/' "$T/cap.log" | wc -l)
  # hb_period_s 0.1, plus one on every change: at least 8 per second of capture
  if fcmp "$hb" '>=' "$(awk -v s="$span" 'BEGIN { print int(s * 8) }')"; then
    ok "cu.heartbeat: $hb heartbeats in $span s"
  else
    fail "cu.heartbeat: $hb heartbeats in $span s (hb_period_s 0.1)"
  fi
  echo "GUEST NUMBERS candump frames=$frames span_s=$span heartbeats=$hb"
  wait_status cu.disabled '^state=DISABLED' 3

  # -- the watchdog: restore the defaults (host_timeout_s 0.5), enable, then stay silent
  run A.restore_defaults 0 $SC restore defaults
  run A.get_default 0 $SC get host_timeout_s && has A.get_default '^host_timeout_s=0\.5$'
  run A.enable_silent 0 $SC enable
  sleep 1.2
  wait_status A.watchdog '^state=(FAULT|DISABLED) faults=[a-z_,]*host_lost' 2
  run A.clear2 0 $SC clear

  # -- a script session: waits longer than the watchdog, KEEPALIVE fed by servoctl
  cat > "$T/session.txt" <<'SCRIPT'
# the whole session from one file; every wait is longer than host_timeout_s = 0.5
enable
move 20
wait 1.5
status
track 2 1
wait 2
status
gains 0.8 0.005 0.01
wait 0.8
set eps_mm 0.005
get eps_mm
hold
wait 0.7
disable
SCRIPT
  if run A.script 0 $SC script "$T/session.txt"; then
    has A.script_move 'state=(HOLD|POSITIONING) faults=none.* pos_mm=(19\.9|20\.0)'
    has A.script_track 'state=TRACKING faults=none'
    has A.script_get '^eps_mm=0\.005'
  fi
  wait_status A.script_after '^state=DISABLED faults=none' 3
  printf 'enable\nmove 500\ndisable\n' > "$T/refused.txt"
  if run A.script_refused 1 $SC script "$T/refused.txt" && has A.script_refused 'refused' "$T/err"; then
    # it stopped at the refusal: the enable answered, the disable never sent
    [ "$(grep -c '^ok' "$T/out")" -eq 1 ] && has A.script_stopped '^ok state=HOLD'
  fi
  run A.disable_end 0 $SC disable
  drive_stop A
fi

# ---- 3 pacing and tracking: quiet window vs a flood of another node's frames --------------
# window NAME LOAD: a drive tracks 2 mm at 1 Hz for 6 s under a servoctl script, and for 5 of
# the tracked seconds LOAD runs beside it: none (quiet); flood: cangen floods node 5's DISABLE
# (0x0A3) at full rate (a wrong filter would let it disable the drive); hog: a plain CPU hog
# without CAN (yes), the reference for what sharing the guest's one CPU costs by itself.
window() {
  wname=$1 load=$2
  drive_start "$wname" --csv "$T/$wname.csv" || return 1
  printf 'enable\ntrack 2 1\nwait 6\nstatus\nhold\nwait 0.3\ndisable\n' > "$T/$wname.txt"
  $SC --timeout 2 script "$T/$wname.txt" > "$T/$wname.out" 2> "$T/$wname.err" &
  SP=$!
  wait_status "$wname.tracking_started" '^state=TRACKING' 5
  tx0=$(cat /sys/class/net/"$IF"/statistics/tx_packets)
  case $load in
    flood) cangen "$IF" -I 0A3 -L 8 -D 0000000000000000 -g 0 -i > /dev/null 2>&1 & ;;
    hog) yes > /dev/null & ;;
    *) sleep 5 & ;;
  esac
  FP=$!
  sleep 5
  kill "$FP" 2>/dev/null
  wait "$FP" 2>/dev/null
  tx1=$(cat /sys/class/net/"$IF"/statistics/tx_packets)
  wait "$SP"
  src=$?
  [ "$src" -eq 0 ] || fail "$wname: servoctl script exit $src: $(oneline "$T/$wname.err")"
  has "$wname.tracking" '^state=TRACKING faults=none' "$T/$wname.out"
  drive_stop "$wname"
  FRAMES=$((tx1 - tx0))
  # Tracking error over the tracked ticks from 1 s after entering TRACKING (state 3) on.
  awk -F, -v n="$wname" 'NR > 1 && $8 == 3 { if (!k0) k0 = $1; if ($1 - k0 >= 100 && $1 - k0 < 500) { e = $5 + 0; s += e * e; c++; if (e < 0) e = -e; if (e > m) m = e } }
    END { if (!c) { printf "%s samples=0\n", n; exit } ms = s / c; r = (ms > 1) ? ms : 1; for (i = 0; i < 60; i++) r = (r + ms / r) / 2
          printf "%s err_rms_mm=%.6f err_max_mm=%.6f samples=%d\n", n, r, m, c }' "$T/$wname.csv" > "$T/$wname.err_stats"
  echo "GUEST NUMBERS $(cat "$T/$wname.err_stats") bus_frames=$FRAMES"
}
window quiet none
window hog hog
window flood flood
if [ -f "$T/quiet.summary" ] && [ -f "$T/flood.summary" ]; then
  qo=$(num overruns "$T/quiet.summary") fo=$(num overruns "$T/flood.summary")
  ql=$(num late_max_us "$T/quiet.summary") fl=$(num late_max_us "$T/flood.summary")
  qr=$(num late_rms_us "$T/quiet.summary") fr=$(num late_rms_us "$T/flood.summary")
  qrx=$(num rx "$T/quiet.summary") frx=$(num rx "$T/flood.summary")
  qe=$(num err_rms_mm "$T/quiet.err_stats") fe=$(num err_rms_mm "$T/flood.err_stats")
  qm=$(num err_max_mm "$T/quiet.err_stats") fm=$(num err_max_mm "$T/flood.err_stats")
  echo "GUEST NUMBERS pacing quiet: overruns=$qo late_max_us=$ql late_rms_us=$qr rx=$qrx err_rms_mm=$qe err_max_mm=$qm"
  [ -f "$T/hog.summary" ] && echo "GUEST NUMBERS pacing hog: overruns=$(num overruns "$T/hog.summary") late_max_us=$(num late_max_us "$T/hog.summary") late_rms_us=$(num late_rms_us "$T/hog.summary") rx=$(num rx "$T/hog.summary") err_rms_mm=$(num err_rms_mm "$T/hog.err_stats") (a CPU hog, no CAN)"
  echo "GUEST NUMBERS pacing flood: overruns=$fo late_max_us=$fl late_rms_us=$fr rx=$frx err_rms_mm=$fe err_max_mm=$fm flood_frames=$FRAMES flood_rate_hz=$((FRAMES / 5))"
  # A flood worth the name: at least 1000 frames/s of another node's traffic.
  fcmp "$FRAMES" '>=' 5000 || fail "flood: only $FRAMES frames on $IF in 5 s"
  # The kernel filter: the drive receives about as many frames as in the quiet window.
  fcmp "$frx" '<=' "$((qrx + 50))" || fail "flood: drive rx=$frx vs quiet rx=$qrx: other nodes' frames reach the drive"
  # Pacing. The flood shares the guest's one CPU with the drive (cangen -g 0 on vcan: several
  # 10^4 frames/s on the guest's 250 MIPS CPU, more than a 1 Mbit/s bus carries) and the kernel
  # delivers and filters every frame. A drive that saw them would miss nearly every tick (rx
  # above proves it does not see them). Bounds: overruns at most 1 % of the ticks (+1) above the
  # quiet window's, the worst lateness at most one period above it, the rms lateness (jitter)
  # at most twice the quiet one + 250 us. (Set for the guest's instruction-counted clock, see
  # run_guest.sh; with real-time TCG on a busy host the host's load dominates all three.)
  ft=$(num ticks "$T/flood.summary")
  per=$(grep '^drive: ready' "$T/flood.stderr" | head -n 1 > "$T/ready"; num period_us "$T/ready")
  olim=$((qo + 1 + ${ft:-0} / 100))
  fcmp "$fo" '<=' "$olim" || fail "flood: overruns=$fo vs quiet $qo (limit $olim in $ft ticks)"
  lim=$(awk -v q="$ql" -v p="${per:-10000}" 'BEGIN { printf "%.1f", q + p }')
  fcmp "$fl" '<=' "$lim" || fail "flood: late_max_us=$fl vs quiet $ql (limit $lim)"
  rlim=$(awk -v q="$qr" 'BEGIN { printf "%.1f", 2 * q + 250 }')
  fcmp "$fr" '<=' "$rlim" || fail "flood: late_rms_us=$fr vs quiet $qr (limit $rlim)"
  # Tracking: the same error within 20 % (+ 1 um). (The plant steps once per tick, so a late
  # tick does not change it; a command lost or a frame of the flood taken for ours would.)
  if [ -n "$qe" ] && [ -n "$fe" ]; then
    elim=$(awk -v q="$qe" 'BEGIN { printf "%.6f", 1.2 * q + 0.001 }')
    fcmp "$fe" '<=' "$elim" || fail "flood: err_rms_mm=$fe vs quiet $qe (limit $elim)"
  else
    fail "tracking error: no TRACKING samples in the csv (quiet '$qe', flood '$fe')"
  fi
fi

# 5 commissioning end to end on IFACE (issue 18): a drive on its defaults, the pmslm axis with a
#   6 kg carriage, commissioned by servoctl commission (excitation in HOLD, block uploads, the fit,
#   two verification runs of 1 Hz 5 mm, SAVE); the parameter file and the report checked, and the
#   drive then tracks with what was saved.
if drive_start C --plant pmslm --axis mass_kg=6; then
  run C.commission 0 $SC commission --verify-amp 5 --verify-freq 1 --candidates 2 \
    --report "$T/commission.json" --out "$T/commission.params"
  has C.report '"result":"ok"' "$T/commission.json"
  has C.saved '"saved":true' "$T/commission.json"
  has C.rate '"rate_hz":100,' "$T/commission.json"   # measured from the heartbeats (ctrl_rate_hz 0)
  has C.params '^model_na = [1-4]$' "$T/commission.params"
  run C.status 0 $SC status && has C.status '^state=DISABLED faults=none'
  run C.restore 0 $SC restore
  run C.model 0 $SC get model_na && has C.model "^model_na=$(awk '$1 == "model_na" { print $3 }' "$T/commission.params")\$"
  drive_stop C
fi

# 4 the socket gtests that skip on a kernel without CAN (test_can_socketcan: the filter and
#   loopback on vcan0, the drive on vcan0, SIGTERM): here they must run, none skipped.
if command -v test_can_socketcan >/dev/null 2>&1; then
  SERVO_SIM_EXE=$(command -v servo_sim) test_can_socketcan --gtest_filter='SocketcanVcan.*:DriveCan.RunsOnVcan0*:DriveCan.Sigterm*' > "$T/gtest" 2>&1
  grc=$?
  if [ "$grc" -eq 0 ] && grep -q '^\[  PASSED  \] 3 tests' "$T/gtest" && ! grep -q 'SKIPPED' "$T/gtest"; then
    ok "socket gtests on $IF: 3 passed, none skipped"
  else
    fail "socket gtests on $IF: exit $grc: $(grep -E 'FAILED|SKIPPED|Failure' "$T/gtest" | head -n 3 | tr '\n' ' ')"
  fi
fi

echo "GUEST NUMBERS scenario_guest_s=$(awk -v a="$T0" -v b="$(cut -d' ' -f1 /proc/uptime 2>/dev/null || echo 0)" 'BEGIN { printf "%.1f", b - a }') checks_failed=$NFAIL"
if [ "$NFAIL" -eq 0 ]; then
  echo "GUEST RESULT PASS"
else
  more=""
  [ "$NFAIL" -gt 1 ] && more=" (+$((NFAIL - 1)) more)"
  echo "GUEST RESULT FAIL $FIRST$more"
fi
