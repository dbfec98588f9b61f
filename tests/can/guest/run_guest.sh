#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# run_guest.sh --work DIR --kernel-dir DIR --servo-sim EXE --servoctl EXE [--timeout S]
# The end-to-end SocketCAN session in a guest kernel (this machine's kernel has no CAN):
# fetch Debian's kernel into --kernel-dir (reused when already there), build the initramfs
# (busybox, can-utils, servo_sim, servoctl, the CAN modules, guest_init.sh as /init and
# scenario.sh), boot it under QEMU (TCG, one CPU; the uncompressed PVH vmlinux when
# fetch_kernel.sh made one, else the bzImage), copy the guest's serial output here and
# exit 0 only when the guest printed "GUEST RESULT PASS". Prints the boot time (QEMU start to
# the scenario's start, measured here) and the total time.
#
# The guest's clock is QEMU's instruction counter (-icount shift=2,sleep=off: a 250 MIPS CPU
# whose idle time is skipped): the drive's pacing is then measured on a CPU of fixed speed, the
# same on a loaded or an idle host, and the guest's idle seconds cost no wall-clock time. With
# real-time TCG the host's load shows up as the guest's lateness (tens of ms on a busy machine).
# Environment: SERVO_GUEST_ICOUNT=off (real-time TCG) or another -icount value;
# SERVO_GUEST_QEMU_ARGS adds QEMU arguments.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

work="" kdir="" servo_sim="" servoctl="" socket_tests="" limit=150
icount=${SERVO_GUEST_ICOUNT:-shift=2,sleep=off}
clock_args="-icount $icount"
[ "$icount" = off ] && clock_args=""
while [ $# -gt 0 ]; do
  case "$1" in
    --work) work=$2; shift 2 ;;
    --kernel-dir) kdir=$2; shift 2 ;;
    --servo-sim) servo_sim=$2; shift 2 ;;
    --servoctl) servoctl=$2; shift 2 ;;
    --socket-tests) socket_tests=$2; shift 2 ;;
    --timeout) limit=$2; shift 2 ;;
    *) echo "run_guest.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$work" ] && [ -n "$kdir" ] && [ -n "$servo_sim" ] && [ -n "$servoctl" ] ||
  { echo "usage: run_guest.sh --work DIR --kernel-dir DIR --servo-sim EXE --servoctl EXE [--timeout S]" >&2; exit 2; }

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
t_start=$(now)

for tool in qemu-system-x86_64 cansend candump cangen; do
  command -v "$tool" >/dev/null || { echo "run_guest.sh: $tool not found" >&2; exit 1; }
done
mkdir -p "$work"

vmlinuz=$("$here/fetch_kernel.sh" "$kdir")
# The uncompressed PVH kernel when fetch_kernel.sh made one: QEMU enters it directly.
kernel=$vmlinuz
[ -f "$kdir/vmlinux" ] && kernel=$kdir/vmlinux
echo "guest: kernel $(cat "$kdir/package" 2>/dev/null || echo '?') ($kernel), clock: ${clock_args:-real-time TCG}"

initrd="$work/initrd.cpio"
"$here/make_initramfs.sh" "$initrd" "$kdir" "$here" \
  "$(command -v cansend)" "$(command -v candump)" "$(command -v cangen)" \
  "$servo_sim" "$servoctl" ${socket_tests:+"$socket_tests"} >/dev/null
echo "guest: initramfs $initrd ($(( $(wc -c < "$initrd") / 1024 )) KiB)"

serial="$work/serial.log"
clean="$work/guest.log"
# boot_guest: run QEMU to its end (or the time limit); sets t_qemu, t_end, boot_s, timed_out.
# The boot time runs from QEMU's start to the guest's "GUEST SCENARIO START", seen here.
boot_guest() {
  : > "$serial"
  boot_s="" timed_out=0
  t_qemu=$(now)
  # shellcheck disable=SC2086
  qemu-system-x86_64 -accel tcg $clock_args -smp 1 -m 512 -nographic -no-reboot -net none \
    -kernel "$kernel" -initrd "$initrd" -append "console=ttyS0 quiet panic=-1" \
    ${SERVO_GUEST_QEMU_ARGS:-} < /dev/null > "$serial" 2>&1 &
  local qemu=$! deadline
  deadline=$(awk -v t="$t_qemu" -v l="$limit" 'BEGIN { printf "%d", t + l }')
  while kill -0 "$qemu" 2>/dev/null; do
    if [ -z "$boot_s" ] && grep -q 'GUEST SCENARIO START' "$serial"; then
      boot_s=$(elapsed "$t_qemu" "$(now)")
    fi
    if [ "$(date +%s)" -ge "$deadline" ]; then
      timed_out=1
      kill "$qemu" 2>/dev/null || true
      break
    fi
    sleep 0.1
  done
  wait "$qemu" 2>/dev/null || true
  t_end=$(now)
}
boot_guest
if [ "$kernel" != "$vmlinuz" ] && [ "$timed_out" -eq 0 ] && ! grep -q 'GUEST BOOTED' "$serial"; then
  # QEMU refused the PVH kernel (or it did not boot): once more with the bzImage.
  echo "guest: $kernel did not boot ($(tr -d '\r' < "$serial" | grep -v '^$' | tail -n 1)); booting $vmlinuz"
  kernel=$vmlinuz
  boot_guest
fi
[ -n "$boot_s" ] || { grep -q 'GUEST SCENARIO START' "$serial" && boot_s="<$(elapsed "$t_qemu" "$t_end")"; } || boot_s="none"

# The serial console as text: no carriage returns, no terminal escape sequences.
tr -d '\r' < "$serial" | sed -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1bc//g' > "$clean"

echo "---- guest console ($clean) ----"
if grep -q 'GUEST BOOTED' "$clean"; then
  sed -n '/GUEST BOOTED/,$p' "$clean" | sed 's/^.*\(GUEST BOOTED\)/\1/'
else
  tail -n 40 "$clean"   # the guest never reached /init: QEMU's and the kernel's last words
fi
echo "---- end of guest console ----"
verdict=$(grep -o 'GUEST RESULT .*' "$clean" | tail -n 1 || true)
echo "guest: boot_s=$boot_s (QEMU start to scenario start) qemu_s=$(elapsed "$t_qemu" "$t_end") total_s=$(elapsed "$t_start" "$t_end")"
grep -o 'GUEST NUMBERS .*' "$clean" | sed 's/^GUEST NUMBERS /guest: /' || true
if [ "$timed_out" -eq 1 ]; then
  echo "guest: FAIL: QEMU still running after ${limit} s, killed"
  exit 1
fi
case "$verdict" in
  "GUEST RESULT PASS") echo "guest: PASS"; exit 0 ;;
  "") echo "guest: FAIL: no verdict from the guest (see $clean)"; exit 1 ;;
  *) echo "guest: FAIL: ${verdict#GUEST RESULT FAIL }"; exit 1 ;;
esac
