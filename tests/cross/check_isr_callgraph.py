#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""No soft double and no 64-bit division on the control interrupt's path (issue 19).

Usage: check_isr_callgraph.py --objdump OBJDUMP --elf ELF [--root FUNC] [--indirect CALLER=GLOB]...
                              [--expect-banned NAME]

Disassembles ELF (objdump -d) and walks every function reachable from FUNC (default servo_isr)
through its direct calls and branches to other functions (bl, blx, b, b<cond>, cbz/cbnz to a
symbol: tail calls included). An indirect call or jump through a register (blx rN, bx rN other
than bx lr, ldr pc / mov pc / pop {..., pc} are returns) is resolved only by --indirect
CALLER=GLOB: its targets are every function whose name matches GLOB (e.g. the mode table's
actions, servo_mode_event=act_*); an unresolved one is a failure, since it could reach anything.
CALLER also names GCC's copies of that function (CALLER.constprop.0, CALLER.isra.0,
CALLER.lto_priv.0, ...: whole-program optimisation makes them), which hold its indirect call.

Fails (exit status 1) on any reachable libgcc helper of these kinds, with the path to it:
  soft double     __aeabi_d*, __aeabi_f2d, __aeabi_i2d, __aeabi_ui2d, __aeabi_l2d, __aeabi_ul2d,
                  and every __*df* helper (__adddf3, __muldf3, __extendsfdf2, __fixunsdfsi, ...)
  float <-> int64 __aeabi_f2lz, __aeabi_f2ulz, __aeabi_l2f, __aeabi_ul2f, __fixsfdi, __fixunssfdi,
                  __floatdisf, __floatundisf
  64-bit division __aeabi_ldivmod, __aeabi_uldivmod, __udivmoddi4, __divdi3, __udivdi3, __moddi3,
                  __umoddi3, __divmoddi4
The walk does not descend into a banned helper (the first one on a path is the finding).
--expect-banned NAME inverts the verdict for the fixtures: exit 0 only when NAME is among the
findings (the check can fail, and names what it found).
Prints "functions=N" (reachable) and one "banned: HELPER via PATH" line per finding.
"""
import argparse
import fnmatch
import re
import subprocess
import sys

DISASM_FN = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
TARGET = re.compile(r"<([^>+]+)(?:\+0x[0-9a-f]+)?>")
BRANCH = re.compile(r"^(bl|blx|b|b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)|cbz|cbnz)$")

INT64_HELPERS = {
    "__aeabi_f2lz", "__aeabi_f2ulz", "__aeabi_l2f", "__aeabi_ul2f", "__fixsfdi", "__fixunssfdi",
    "__floatdisf", "__floatundisf",
}
DIV64_HELPERS = {
    "__aeabi_ldivmod", "__aeabi_uldivmod", "__udivmoddi4", "__divdi3", "__udivdi3", "__moddi3",
    "__umoddi3", "__divmoddi4",
}
DOUBLE_HELPERS = {"__aeabi_f2d", "__aeabi_i2d", "__aeabi_ui2d", "__aeabi_l2d", "__aeabi_ul2d"}


def banned(name):
    """The helper's kind, or None."""
    if name in INT64_HELPERS:
        return "float<->int64"
    if name in DIV64_HELPERS:
        return "64-bit division"
    if name in DOUBLE_HELPERS or name.startswith("__aeabi_d") or (name.startswith("__") and "df" in name):
        return "soft double"
    return None


def graph(objdump, elf):
    """{function: set of callees} ('__indirect' for a call or jump through a register)."""
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], check=True, capture_output=True,
                         text=True).stdout
    calls, cur = {}, None
    ins = re.compile(r"^\s*[0-9a-f]+:\s+(\S+)\s*(.*)$")
    for line in out.splitlines():
        m = DISASM_FN.match(line)
        if m:
            cur = m.group(2)
            calls.setdefault(cur, set())
            continue
        m = ins.match(line)
        if not m or cur is None:
            continue
        op, args = m.group(1), m.group(2)
        base = op.split(".")[0]
        if BRANCH.match(base):
            t = TARGET.search(args)
            if t:
                if t.group(1) != cur:
                    calls[cur].add(t.group(1))
            elif base in ("blx", "b", "bl"):
                calls[cur].add("__indirect")
        elif base == "bx" and not args.startswith("lr"):
            calls[cur].add("__indirect")
    return calls


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--objdump", required=True)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--root", default="servo_isr")
    ap.add_argument("--indirect", action="append", default=[])
    ap.add_argument("--expect-banned")
    a = ap.parse_args()
    calls = graph(a.objdump, a.elf)
    if a.root not in calls:
        sys.exit("check_isr_callgraph: no function %s in %s" % (a.root, a.elf))
    indirect = {}
    for spec in a.indirect:
        caller, glob = spec.split("=", 1)
        indirect.setdefault(caller, []).extend(f for f in calls if fnmatch.fnmatch(f, glob))
    problems, findings = [], []
    seen = {a.root: [a.root]}
    todo = [a.root]
    while todo:
        f = todo.pop()
        for c in sorted(calls.get(f, ())):
            if c == "__indirect":
                targets = indirect.get(f) or indirect.get(f.split(".")[0])
                if not targets:
                    problems.append("unresolved indirect call in %s (path %s)" % (f, " > ".join(seen[f])))
                    continue
            else:
                targets = [c]
            for t in targets:
                if t in seen:
                    continue
                seen[t] = seen[f] + [t]
                kind = banned(t)
                if kind:
                    findings.append((t, kind, " > ".join(seen[t])))
                    continue  # the first banned helper on a path is the finding
                if t not in calls:
                    problems.append("callee %s not in the image (path %s)" % (t, " > ".join(seen[t])))
                    continue
                todo.append(t)
    print("functions=%d" % len(seen))
    for t, kind, path in findings:
        print("banned: %s (%s) via %s" % (t, kind, path))
    for p in problems:
        print("problem: " + p)
    if a.expect_banned:
        hit = any(t == a.expect_banned for t, _, _ in findings)
        print("expected %s: %s" % (a.expect_banned, "found" if hit else "NOT found"))
        return 0 if hit else 1
    return 1 if (findings or problems) else 0


if __name__ == "__main__":
    sys.exit(main())
