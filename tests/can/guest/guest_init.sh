#!/bin/sh
# SPDX-License-Identifier: MIT
# /init of the CAN guest (PID 1, busybox sh): mount the pseudo file systems, load the CAN modules
# in order (the .deb has no modules.dep), bring up vcan0, run /scenario.sh, power off. Every line
# the host matches starts with "GUEST ". The scenario prints the verdict; this file prints one
# only when the scenario could not start or died without one.
export PATH=/bin
mount -t devtmpfs dev /dev 2>/dev/null
exec </dev/console >/dev/console 2>&1
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t tmpfs -o size=64m tmp /tmp
dmesg -n 1 2>/dev/null   # kernel messages off the console: they would interleave with ours

halt_guest() {
  sync
  poweroff -f
  sleep 5
  exit 1   # PID 1 exiting panics the kernel; panic=-1 and -no-reboot end QEMU
}
guest_fail() {
  echo "GUEST RESULT FAIL $*"
  halt_guest
}

echo "GUEST BOOTED uptime_s=$(cut -d' ' -f1 /proc/uptime) kernel=$(uname -r)"
while read -r m; do
  insmod "/modules/$m" || guest_fail "insmod $m"
done < /modules/order
ip link add dev vcan0 type vcan || guest_fail "ip link add dev vcan0 type vcan"
ip link set up vcan0 || guest_fail "ip link set up vcan0"
ip link set lo up 2>/dev/null

echo "GUEST SCENARIO START uptime_s=$(cut -d' ' -f1 /proc/uptime)"
sh /scenario.sh vcan0 2>&1 | tee /tmp/scenario.out
grep -q '^GUEST RESULT ' /tmp/scenario.out || echo "GUEST RESULT FAIL scenario ended without a verdict"
halt_guest
