#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Compare a register header's base addresses and offsets with a list taken from the manual.

Usage: check_reg_offsets.py HEADER LIST [--partial]

HEADER: #define NAME_BASE <value> and #define NAME_OFS <value> (hex or decimal, suffixes u/U/L
or UINT32_C(...)); GPIO_BANK_STRIDE and PIEVECT_*_OFS are checked the same way.
LIST: lines "NAME VALUE SOURCE..." ('#' comments); NAME is the macro without _OFS.
Fails (exit 1, one line each) on a listed name missing from the header, a different value,
or (unless --partial) a header macro the list does not cover.
"""
import re
import sys

DEFINE = re.compile(r"^\s*#\s*define\s+(\w+?)(_OFS|_BASE|_STRIDE)\s+(?:U?INT32_C\()?\s*(0[xX][0-9A-Fa-f]+|\d+)[uUlL]*\)?")


def header_values(path):
    vals = {}
    for line in open(path, encoding="utf-8"):
        m = DEFINE.match(line)
        if m:
            name = m.group(1) + ("" if m.group(2) == "_OFS" else m.group(2))
            vals[name] = int(m.group(3), 0)
    return vals


def list_values(path):
    vals = {}
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        line = line.split("#", 1)[0].strip() if line.lstrip().startswith("#") else line.strip()
        if not line:
            continue
        parts = line.split()
        vals[parts[0]] = (int(parts[1], 0), n)
    return vals


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    hdr, lst = header_values(sys.argv[1]), list_values(sys.argv[2])
    partial = "--partial" in sys.argv[3:]
    bad = 0
    for name, (v, n) in sorted(lst.items()):
        if name not in hdr:
            if not partial:
                print(f"{sys.argv[2]}:{n}: {name} is not defined in the header")
                bad += 1
        elif hdr[name] != v:
            print(f"{sys.argv[2]}:{n}: {name}: header 0x{hdr[name]:X}, manual 0x{v:X}")
            bad += 1
    for name in sorted(set(hdr) - set(lst)):
        print(f"{sys.argv[1]}: {name} = 0x{hdr[name]:X} is not in the list (unchecked)")
        bad += 1
    checked = len(set(hdr) & set(lst))
    print(f"register offsets: {checked} checked, {bad} problems")
    if checked == 0:
        return 2
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
