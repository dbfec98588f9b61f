#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Portability rules of firmware/ and hal/ (see the brief, "Rules of the core").

Fails (exit 1, one line per hit: file:line: rule: text) on 8-bit types (C28x has a 16-bit char),
the double type (C28x double is 32 or 64 bits by ABI; the core is float32), heap and stdio calls,
any #include of a system header beyond <stdint.h> <stdbool.h> <stddef.h> <math.h>, and any
project #include outside "servo/..." and "hal/..." (the core never sees a board or host_sim);
and on math.h functions other than sqrtf and fabsf. Comments and string literals are ignored.
Usage: check_portable.py PATH... (directories are searched for *.c and *.h).
"""
import os
import re
import sys

ALLOWED_SYSTEM = {"stdint.h", "stdbool.h", "stddef.h", "math.h"}
RULES = [
    ("8-bit type", re.compile(r"\b(u?int8_t|u?int_fast8_t|signed\s+char|unsigned\s+char)\b")),
    ("double", re.compile(r"\bdouble\b")),
    ("heap", re.compile(r"\b(malloc|calloc|realloc|free|alloca)\s*\(")),
    ("stdio", re.compile(r"\b(printf|fprintf|sprintf|snprintf|puts|putchar|fopen|FILE)\b")),
    ("libm beyond sqrtf/fabsf", re.compile(
        r"\b(sinf?|cosf?|tanf?|expf?|logf?|powf?|atan2f?|sqrt|fabs|floorf?|ceilf?|fmodf?|roundf?)\s*\(")),
]
INCLUDE = re.compile(r'^\s*#\s*include\s*<([^>]+)>')
LOCAL_INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
ALLOWED_LOCAL = ("servo/", "hal/")


def strip(text):
    """Blank out comments and string/char literals, keeping line numbers."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + (c if j < n else ""))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def check_file(path):
    hits = []
    with open(path, encoding="utf-8") as f:
        raw = f.read()
    for no, line in enumerate(raw.splitlines(), 1):
        m = INCLUDE.match(line)
        if m and m.group(1) not in ALLOWED_SYSTEM:
            hits.append(f"{path}:{no}: system header <{m.group(1)}> not allowed: {line.strip()}")
        m = LOCAL_INCLUDE.match(line)
        if m and not m.group(1).startswith(ALLOWED_LOCAL):
            hits.append(f"{path}:{no}: project header \"{m.group(1)}\" outside servo/ and hal/: "
                        f"{line.strip()}")
    code = strip(raw)
    for no, line in enumerate(code.splitlines(), 1):
        if INCLUDE.match(line) or LOCAL_INCLUDE.match(line):
            continue
        for name, rx in RULES:
            if rx.search(line):
                hits.append(f"{path}:{no}: {name}: {raw.splitlines()[no - 1].strip()}")
    return hits


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    files = []
    for p in argv[1:]:
        if os.path.isdir(p):
            for root, _, names in os.walk(p):
                files += [os.path.join(root, x) for x in sorted(names) if x.endswith((".c", ".h"))]
        else:
            files.append(p)
    if not files:
        print("check_portable: no C files under", " ".join(argv[1:]))
        return 2
    hits = [h for f in sorted(files) for h in check_file(f)]
    for h in hits:
        print(h)
    print(f"check_portable: {len(files)} files, {len(hits)} violations")
    return 1 if hits else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
