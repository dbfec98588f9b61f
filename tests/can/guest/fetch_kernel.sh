#!/bin/sh
# SPDX-License-Identifier: MIT
# fetch_kernel.sh DIR: Debian's current kernel for the CAN guest, unpacked into DIR (no install).
# Prints the path of the vmlinuz on stdout (the only line it prints there); progress on stderr.
# Idempotent: a DIR that already holds an unpacked kernel (DIR/.complete) is reused as it is.
# Also DIR/vmlinux, the uncompressed ELF kernel, when it has the PVH entry note (QEMU then boots
# it directly: no firmware, no decompression under emulation, some 5 s less per boot).
# The .deb has no modules.dep, so the CAN modules are copied, decompressed, to DIR/modules/ in
# load order (can, can-raw, can-gw, can-dev, vcan) and listed in DIR/modules/order.
set -eu
[ $# -eq 1 ] || { echo "usage: fetch_kernel.sh DIR" >&2; exit 2; }
dir=$1
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

if [ -f "$dir/.complete" ] && [ -f "$dir/vmlinuz" ] && [ -f "$dir/modules/order" ]; then
  echo "$dir/vmlinuz"
  exit 0
fi

for tool in apt-get apt-cache dpkg-deb xz; do
  command -v "$tool" >/dev/null 2>&1 || { echo "fetch_kernel.sh: $tool not found" >&2; exit 1; }
done

# The meta package names the versioned image (it changes with each security update).
pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
      sed -n 's/^ *Depends: *\(linux-image-[0-9][^ ]*\).*/\1/p' | head -n 1)
work=$(mktemp -d "$dir/.dl.XXXXXX")
# As root, apt-get download hands the file to the _apt user, who cannot write here: say root.
dl_opts="-q"
[ "$(id -u)" -ne 0 ] || dl_opts="-q -o APT::Sandbox::User=root"
trap 'rm -rf "$work"' EXIT
if [ -z "$pkg" ]; then
  # No usable cache entry: read it from the meta package itself.
  (cd "$work" && apt-get download $dl_opts linux-image-amd64 >&2)
  pkg=$(dpkg-deb -f "$work"/linux-image-amd64_*.deb Depends |
        tr ',' '\n' | sed -n 's/^ *\(linux-image-[0-9][^ (|]*\).*/\1/p' | head -n 1)
fi
[ -n "$pkg" ] || { echo "fetch_kernel.sh: cannot tell which kernel linux-image-amd64 names" >&2; exit 1; }
echo "fetch_kernel.sh: downloading $pkg" >&2

if ! (cd "$work" && apt-get download $dl_opts "$pkg" >&2); then
  # A stale package list names a version the mirror no longer has: refresh once when allowed.
  if [ "$(id -u)" -eq 0 ]; then
    echo "fetch_kernel.sh: download failed; apt-get update and retry" >&2
    apt-get update -q >&2
    pkg2=$(apt-cache depends linux-image-amd64 2>/dev/null |
           sed -n 's/^ *Depends: *\(linux-image-[0-9][^ ]*\).*/\1/p' | head -n 1)
    [ -n "$pkg2" ] && pkg=$pkg2
    (cd "$work" && apt-get download $dl_opts "$pkg" >&2)
  else
    echo "fetch_kernel.sh: apt-get download $pkg failed (run apt-get update?)" >&2
    exit 1
  fi
fi

deb=$(ls "$work"/"$pkg"_*.deb | head -n 1)
mkdir -p "$work/root"
dpkg-deb -x "$deb" "$work/root"
vmlinuz=$(ls "$work"/root/boot/vmlinuz-* | head -n 1)
kver=${vmlinuz##*/vmlinuz-}
moddir="$work/root/lib/modules/$kver"
[ -d "$moddir" ] || moddir="$work/root/usr/lib/modules/$kver"
[ -d "$moddir" ] || { echo "fetch_kernel.sh: no modules for $kver in $deb" >&2; exit 1; }

rm -rf "$dir/modules" "$dir/vmlinuz" "$dir/vmlinux" "$dir/.complete"
mkdir -p "$dir/modules"
: > "$dir/modules/order"
for m in can can-raw can-gw can-dev vcan; do
  f=$(find "$moddir" -name "$m.ko" -o -name "$m.ko.xz" -o -name "$m.ko.zst" -o -name "$m.ko.gz" | head -n 1)
  if [ -z "$f" ]; then
    [ "$m" = can-gw ] && continue   # optional: the scenario does not route frames
    echo "fetch_kernel.sh: module $m not in $pkg" >&2; exit 1
  fi
  case "$f" in
    *.xz) xz -dc "$f" > "$dir/modules/$m.ko" ;;
    *.zst) zstd -dcq "$f" > "$dir/modules/$m.ko" ;;
    *.gz) gzip -dc "$f" > "$dir/modules/$m.ko" ;;
    *) cp "$f" "$dir/modules/$m.ko" ;;
  esac
  echo "$m.ko" >> "$dir/modules/order"
done
cp "$vmlinuz" "$dir/vmlinuz"

# vmlinux: the payload of the bzImage (as the kernel's scripts/extract-vmlinux finds it), kept
# only when it is an ELF with the PVH entry note (Xen note type 0x12) that QEMU boots.
extract_vmlinux() {
  for fmt in xz gzip zstd; do
    case $fmt in
      xz) magic=$(printf '\3757zXZ'); dec="xz -dcq" ;;
      gzip) magic=$(printf '\037\213\010'); dec="gzip -dcq" ;;
      zstd) magic=$(printf '\050\265\057\375'); dec="zstd -dcq" ;;
    esac
    command -v "${dec%% *}" >/dev/null 2>&1 || continue
    for off in $(LC_ALL=C grep -obUaF -- "$magic" "$1" 2>/dev/null | cut -d: -f1 | head -n 5); do
      tail -c +$((off + 1)) "$1" | $dec > "$2" 2>/dev/null   # trailing data: an error, output kept
      if [ "$(head -c 4 "$2" | od -An -c | tr -d ' ')" = '177ELF' ]; then
        return 0
      fi
    done
  done
  rm -f "$2"
  return 1
}
if command -v readelf >/dev/null 2>&1 && extract_vmlinux "$vmlinuz" "$work/vmlinux" &&
   readelf -n "$work/vmlinux" 2>/dev/null | grep -q 'Unknown note type: (0x00000012)'; then
  mv "$work/vmlinux" "$dir/vmlinux"
else
  echo "fetch_kernel.sh: no PVH-bootable vmlinux in $pkg; QEMU boots the bzImage" >&2
fi
echo "$pkg" > "$dir/package"
echo "$kver" > "$dir/kernel-release"
touch "$dir/.complete"
echo "$dir/vmlinuz"
