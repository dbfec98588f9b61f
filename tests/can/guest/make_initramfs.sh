#!/bin/sh
# SPDX-License-Identifier: MIT
# make_initramfs.sh OUT KERNEL_DIR GUEST_DIR [PROGRAM ...]
# The CAN guest's initramfs (uncompressed newc cpio) in OUT:
#   /init           GUEST_DIR/guest_init.sh (boot: mounts, CAN modules, vcan0, then the scenario)
#   /scenario.sh    GUEST_DIR/scenario.sh
#   /modules/       KERNEL_DIR/modules/*.ko and their load order (fetch_kernel.sh makes them)
#   /bin/           busybox-static with every applet linked, and each PROGRAM (can-utils, servo_sim,
#                   servoctl) with the shared libraries and dynamic loader ldd names for it.
# /dev/console is written into the archive as a device entry by hand, so no root is needed
# (without it the kernel opens no console for /init and nothing is printed).
set -eu
[ $# -ge 3 ] || { echo "usage: make_initramfs.sh OUT KERNEL_DIR GUEST_DIR [PROGRAM ...]" >&2; exit 2; }
out=$1; kdir=$2; gdir=$3; shift 3

busybox=$(command -v busybox || true)
[ -n "$busybox" ] || { echo "make_initramfs.sh: busybox not found (apt-get install busybox-static)" >&2; exit 1; }
if ldd "$busybox" >/dev/null 2>&1; then
  echo "make_initramfs.sh: $busybox is dynamically linked; busybox-static is needed" >&2; exit 1
fi
command -v cpio >/dev/null 2>&1 || { echo "make_initramfs.sh: cpio not found" >&2; exit 1; }
[ -f "$kdir/modules/order" ] || { echo "make_initramfs.sh: no $kdir/modules/order (run fetch_kernel.sh)" >&2; exit 1; }

root=$(mktemp -d "${TMPDIR:-/tmp}/can-guest-root.XXXXXX")
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/bin" "$root/dev" "$root/proc" "$root/sys" "$root/tmp" "$root/modules" "$root/etc"

cp "$busybox" "$root/bin/busybox"
for applet in $("$busybox" --list); do
  [ "$applet" = busybox ] || ln -s busybox "$root/bin/$applet"
done

cp "$kdir/modules/order" "$root/modules/order"
while read -r m; do cp "$kdir/modules/$m" "$root/modules/$m"; done < "$kdir/modules/order"

cp "$gdir/guest_init.sh" "$root/init"
cp "$gdir/scenario.sh" "$root/scenario.sh"
chmod 755 "$root/init" "$root/scenario.sh"

# Programs and what the dynamic loader needs for them, at the same paths as on the host.
copy_lib() {
  [ -e "$root$1" ] && return 0
  mkdir -p "$root$(dirname "$1")"
  cp -L "$1" "$root$1"
}
for p in "$@"; do
  [ -x "$p" ] || { echo "make_initramfs.sh: $p is not an executable" >&2; exit 1; }
  name=$(basename "$p")
  rm -f "$root/bin/$name"          # a program wins over a busybox applet of the same name
  cp -L "$p" "$root/bin/$name"
  if ldd "$p" >/dev/null 2>&1; then
    for lib in $(ldd "$p" | sed -n 's/.*=> \(\/[^ ]*\) .*/\1/p; s/^[[:space:]]*\(\/[^ ]*\) (.*/\1/p'); do
      copy_lib "$lib"
    done
  fi
done

# The archive: device nodes first (hand-written newc entries), then the tree.
newc_entry() { # name mode major minor
  namesize=$((${#1} + 1))
  printf '070701%08X%08X%08X%08X%08X%08X%08X%08X%08X%08X%08X%08X%08X%s\0' \
    0 "$2" 0 0 1 0 0 0 0 "$3" "$4" "$namesize" 0 "$1"
  pad=$(( (4 - (110 + namesize) % 4) % 4 ))
  [ "$pad" -eq 0 ] || head -c "$pad" /dev/zero
}
tmp_out="$out.tmp"
{
  newc_entry dev $((0040755)) 0 0
  newc_entry dev/console $((0020600)) 5 1
  newc_entry dev/null $((0020666)) 1 3
  newc_entry TRAILER!!! 0 0 0
  # (the kernel reads concatenated archives; this one is padded to 512 bytes as cpio(1) pads)
} > "$tmp_out"
size=$(wc -c < "$tmp_out")
pad=$(( (512 - size % 512) % 512 ))
[ "$pad" -eq 0 ] || head -c "$pad" /dev/zero >> "$tmp_out"
(cd "$root" && find . -mindepth 1 | sed 's|^\./||' | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) >> "$tmp_out"
mv "$tmp_out" "$out"
echo "$out"
