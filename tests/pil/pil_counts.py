#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Exact instruction counts of the drive on mps2-an386, from QEMU's execution log.

Usage: pil_counts.py --qemu "QEMU ARGS" --image ELF --nm NM --count PIL_COUNT --expected counts.txt
                     --out DIR [--update]

Runs the PIL image with `-singlestep -d exec,nochain -D /dev/stdout` (one log line per executed
instruction) piped into pil_count, which counts servo_isr, smrc_arx_compute and smrc_arx_record
from entry to return, callees included (entry addresses from the ELF's symbol table). The i-th
servo_isr call is the i-th line of the image's trace (UART to a file), which gives its state
and flags. Reported per control interrupt in HOLD, POSITIONING and TRACKING with SMRC engaged
(median and max over the session's ticks in that state), the max over every tick of those
states (the TRACKING approach included) that does not enter its state (isr_steady_max), and for
the law (18) step alone (the image's law bench at lag N: compute, record, compute + record; max over the measured steps).
Fails when a count exceeds the value in counts.txt by more than 5 %; --update rewrites it (and
keeps its waive lines). Fails also, whatever counts.txt says, when a count of the control interrupt
exceeds its ceiling (issue 19, CEILINGS below: median 400, max 600 instructions per tick in HOLD,
POSITIONING and TRACKING, the ticks that enter and leave each state included), unless counts.txt
holds a line "waive KEY reason": then it is reported, not failed (a target not met yet; delete the
line once it is, and a law that breaks the ceiling again fails).
--profile (not run by ctest) prints instead, per state, where servo_isr's instructions go:
the instructions executed in each function itself, per tick (QEMU names the function on each
log line).
"""
import argparse
import os
import shlex
import subprocess
import sys

WATCH = ("servo_isr", "smrc_arx_compute", "smrc_arx_record", "smrc_pp_compute", "smrc_pp_record")
# Hard ceilings (issue 19), instructions per tick on the M4F.
CEILINGS = {}
for _k in ("hold", "positioning", "tracking_smrc"):
    CEILINGS["isr_%s_median" % _k] = 400
    for _m in ("max", "entry_max", "exit_max"):
        CEILINGS["isr_%s_%s" % (_k, _m)] = 600
LAW_STEPS = 16  # PIL_LAW_STEPS in boards/qemu-mps2-an386/src/law_bench.c
PP_WARM = 120   # PIL_PP_WARM there: the smrc_pp bench's steps before the measured ones
# Every tick of HOLD, POSITIONING or TRACKING (the approach included) that does not enter its
# state: the ticks without a mode change (issue 19's max, short of the mode changes themselves).
CEILINGS["isr_steady_max"] = 600
# Every tick of the three states, the entering ones too, but the one that takes the session's
# retarget (boards/qemu-mps2-an386/src/pil_script.c: MOVE_TO 11 mm at script tick 50, posted by
# the poll after the 51st tick and taken by the next, the trace's k = 52: k counts ticks from 1):
# what a waive of the retarget on isr_steady_max would otherwise hide.
RETARGET_K = 52
CEILINGS["isr_max_but_retarget"] = 600
# Issue 17: smrc_pp's step (compute + record) within 1.5 x law (18)'s 137 instructions.
CEILINGS["pp_step_lagN"] = 205
STATES = (("hold", "HOLD", lambda st, fl: st == 1),
          ("positioning", "POSITIONING", lambda st, fl: st == 2),
          ("tracking_smrc", "TRACKING, SMRC engaged (lag N)", lambda st, fl: st == 3 and fl & 0x02))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--count", required=True)
    ap.add_argument("--expected", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--update", action="store_true")
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    syms = {}
    for line in subprocess.run([a.nm, a.image], check=True, capture_output=True, text=True).stdout.splitlines():
        f = line.split()
        if len(f) == 3 and f[2] in WATCH:
            syms[f[2]] = f[0]
    missing = [w for w in WATCH if w not in syms]
    if missing:
        sys.exit("pil_counts: no symbol %s in %s" % (", ".join(missing), a.image))

    trace = os.path.join(a.out, "count.trace")
    qemu = shlex.split(a.qemu) + ["-display", "none", "-monitor", "none", "-serial", "file:" + trace,
                                  "-singlestep", "-d", "exec,nochain", "-D", "/dev/stdout", "-kernel", a.image]
    if a.profile:
        return profile(qemu, int(syms["servo_isr"], 16), trace)
    q = subprocess.Popen(qemu, stdout=subprocess.PIPE)
    c = subprocess.run([a.count] + ["%s=%s" % (w, syms[w]) for w in WATCH], stdin=q.stdout,
                       capture_output=True, text=True, timeout=800)
    q.stdout.close()
    rc = q.wait(timeout=60)
    sys.stderr.write(c.stderr)
    if rc != 0 or c.returncode != 0:
        sys.exit("pil_counts: image exit status %d, pil_count %d" % (rc, c.returncode))

    ticks = [l.split() for l in open(trace, encoding="ascii") if not l.startswith("pil:")]
    calls = [l.split() for l in c.stdout.splitlines()]
    isr = [int(x[1]) for x in calls if x[0] == "servo_isr"]
    if len(isr) != len(ticks):
        sys.exit("pil_counts: %d servo_isr calls but %d trace lines" % (len(isr), len(ticks)))
    top = [x for x in calls if x[2] == "0" and x[0] != "servo_isr"]
    comp = [int(x[1]) for x in top if x[0] == "smrc_arx_compute"][-LAW_STEPS:]
    rec = [int(x[1]) for x in top if x[0] == "smrc_arx_record"][-LAW_STEPS:]
    if len(comp) != LAW_STEPS or len(rec) != LAW_STEPS:
        sys.exit("pil_counts: the law bench's steps are missing from the log")

    got = {}
    rows = []
    for key, label, sel in STATES:
        ins = [sel(int(t[1], 16), int(t[2], 16)) for t in ticks]
        v = sorted(n for n, i in zip(isr, ins) if i)
        if not v:
            sys.exit("pil_counts: no tick in %s" % label)
        # The tick that enters the state (its first) and the one that leaves it (the first tick
        # after it, which the trace shows in the next state): the mode changes run in them.
        entry = [n for j, n in enumerate(isr) if ins[j] and (j == 0 or not ins[j - 1])]
        leave = [n for j, n in enumerate(isr) if j > 0 and ins[j - 1] and not ins[j]]
        got["isr_%s_median" % key] = v[len(v) // 2]
        got["isr_%s_max" % key] = v[-1]
        got["isr_%s_entry_max" % key] = max(entry)
        got["isr_%s_exit_max" % key] = max(leave) if leave else 0
        rows.append("| servo_isr, %s (%d ticks) | %d | %d |" % (label, len(v), v[len(v) // 2], v[-1]))
        rows.append("| servo_isr, %s: entering tick (%d) / leaving tick (%d), max | %d | %d |" %
                    (label, len(entry), len(leave), got["isr_%s_entry_max" % key], got["isr_%s_exit_max" % key]))
    enabled = [int(t[1], 16) in (1, 2, 3) for t in ticks]
    steady = [n for j, n in enumerate(isr) if j > 0 and enabled[j] and ticks[j][1] == ticks[j - 1][1]]
    if not steady:
        sys.exit("pil_counts: no tick without a mode change")
    got["isr_steady_max"] = max(steady)
    rows.append("| servo_isr, every tick of HOLD, POSITIONING, TRACKING (approach included) but the entering ones (%d ticks) | %d | %d |" %
                (len(steady), sorted(steady)[len(steady) // 2], got["isr_steady_max"]))
    others = [n for j, n in enumerate(isr) if enabled[j] and int(ticks[j][0], 16) != RETARGET_K]
    got["isr_max_but_retarget"] = max(others)
    rows.append("| servo_isr, every tick of HOLD, POSITIONING, TRACKING but the retarget's (k = %d; %d ticks) | %d | %d |" %
                (RETARGET_K, len(others), sorted(others)[len(others) // 2], got["isr_max_but_retarget"]))
    got["law_compute_lagN"] = max(comp)
    got["law_record"] = max(rec)
    got["law_step_lagN"] = max(x + y for x, y in zip(comp, rec))
    pcomp = [int(x[1]) for x in top if x[0] == "smrc_pp_compute"]
    prec = [int(x[1]) for x in top if x[0] == "smrc_pp_record"]
    blk = PP_WARM + LAW_STEPS
    if len(pcomp) != 2 * blk or len(prec) != 2 * blk:
        sys.exit("pil_counts: the smrc_pp bench's steps are missing from the log (%d, %d)" % (len(pcomp), len(prec)))
    for name, off in (("pp_step_lagN", 0), ("pp_step_lagN_fir9", blk)):
        steps = [pcomp[off + PP_WARM + j] + prec[off + PP_WARM + j] for j in range(LAW_STEPS)]
        got[name] = max(steps)
        rows.append("| smrc_pp step alone (ARX(3,3), lag N = 100%s): compute + record | %d | %d |" %
                    (", fir9" if off else "", sorted(steps)[LAW_STEPS // 2], got[name]))
    rows.append("| law (18) step alone at lag N = 100: smrc_arx_compute | %d | %d |" % (sorted(comp)[LAW_STEPS // 2], max(comp)))
    rows.append("| law (18) step alone: smrc_arx_record | %d | %d |" % (sorted(rec)[LAW_STEPS // 2], max(rec)))
    rows.append("| law (18) step alone: compute + record | %d | %d |" %
                (sorted(x + y for x, y in zip(comp, rec))[LAW_STEPS // 2], got["law_step_lagN"]))
    table = "| Cortex-M4F (QEMU mps2-an386, -O2 -flto) | median | max |\n|---|---|---|\n" + "\n".join(rows) + "\n"
    print(table)
    with open(os.path.join(a.out, "counts.md"), "w", encoding="ascii") as f:
        f.write(table)

    expected, waived = {}, {}
    if os.path.exists(a.expected):
        for line in open(a.expected, encoding="ascii"):
            f = line.split()
            if len(f) >= 2 and f[0] == "waive":
                waived[f[1]] = line.rstrip("\n")
            elif f and not f[0].startswith("#"):
                expected[f[0]] = int(f[1])
    bad = []
    for k, lim in CEILINGS.items():
        if got.get(k, 0) > lim:
            if k in waived:
                print("pil_counts: ceiling waived: %s: %d > %d (%s)" % (k, got[k], lim, waived[k]))
            else:
                bad.append("%s: %d > the ceiling %d (issue 19)" % (k, got[k], lim))
    if a.update:
        with open(a.expected, "w", encoding="ascii") as f:
            f.write("# Instructions executed on QEMU mps2-an386 by %s (tests/pil/pil_counts.py; --update\n"
                    "# rewrites).\n" % os.path.basename(a.image))
            f.write(
                    "# pil.instruction_counts fails when a measurement exceeds its value here by more than 5 %,\n"
                    "# or a servo_isr count its ceiling (pil_counts.py CEILINGS: median 400, max 600) unless\n"
                    "# a 'waive KEY reason' line below names it (a target not met yet; --update keeps them).\n")
            for k, v in got.items():
                f.write("%s %d\n" % (k, v))
            for k in waived:
                f.write(waived[k] + "\n")
        print("pil_counts: %s updated" % a.expected)
        for b in bad:
            print("pil_counts: " + b)
        return 1 if bad else 0
    for k, v in got.items():
        if k not in expected:
            bad.append("%s: %d measured, no stored value" % (k, v))
        elif v * 100 > expected[k] * 105:
            bad.append("%s: %d > %d + 5 %%" % (k, v, expected[k]))
    for b in bad:
        print("pil_counts: " + b)
    return 1 if bad else 0


def profile(qemu, isr, trace):
    """Self instructions per function inside servo_isr, per tick, for each state of STATES."""
    import collections
    q = subprocess.Popen(qemu, stdout=subprocess.PIPE, text=True)
    calls = []  # one Counter per servo_isr call
    inside, ret, prev = False, (), 0
    for line in q.stdout:
        if not line.startswith("Trace "):
            continue
        b = line.index("[")
        pc = int(line[b + 1:].split("/")[1], 16)
        sym = line[line.index("]") + 1:].strip()
        if inside and pc in ret:
            inside = False
        if not inside and pc == isr:
            inside, ret = True, (prev + 2, prev + 4)
            calls.append(collections.Counter())
        if inside:
            calls[-1][sym] += 1
        prev = pc
    if q.wait() != 0:
        sys.exit("pil_counts: image exit status %d" % q.returncode)
    ticks = [l.split() for l in open(trace, encoding="ascii") if not l.startswith("pil:")]
    for key, label, sel in STATES:
        sel_calls = [c for c, t in zip(calls, ticks) if sel(int(t[1], 16), int(t[2], 16))]
        total = collections.Counter()
        for c in sel_calls:
            total.update(c)
        n = max(len(sel_calls), 1)
        print("%s: %d ticks, %.1f instructions per tick" % (label, len(sel_calls), sum(total.values()) / n))
        for sym, v in total.most_common(20):
            print("  %-32s %8.1f" % (sym, v / n))
    return 0


if __name__ == "__main__":
    sys.exit(main())
