#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The firmware's type and library rules on a board's sources (cmake/check_portable.py's
RULES: no 8-bit types, no double, no heap, no stdio, no libm beyond sqrtf/fabsf), without its
include rules (a board includes its own headers). Usage: check_board_rules.py DIR..."""
import glob
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "cmake"))
from check_portable import RULES, strip  # noqa: E402


def main():
    hits, files = 0, []
    for d in sys.argv[1:]:
        files += sorted(glob.glob(os.path.join(d, "**", "*.[ch]"), recursive=True))
    for f in files:
        for n, line in enumerate(strip(open(f, encoding="utf-8").read()).splitlines(), 1):
            for rule, rx in RULES:
                if rx.search(line):
                    print(f"{f}:{n}: {rule}: {line.strip()}")
                    hits += 1
    print(f"board rules: {len(files)} files, {hits} violations")
    return 1 if hits or not files else 0


if __name__ == "__main__":
    sys.exit(main())
