#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Check that the README's table of the control interrupt's counts is the stored counts (ctest
docs.counts_table_matches_pil).

The table (README.md, the rows HOLD, POSITIONING and "TRACKING, SMRC engaged" under the header
"| servo_isr on the M4F | law (18) | with a capture running | smrc_pp (any-axis law) |") gives
each state "median / max" per session; the sessions' counts are tests/pil/counts.txt,
counts_capture.txt and counts_pp.txt (what pil.instruction_counts* measure and fail past + 5 %).
Each median must be isr_<state>_median, each max the largest of isr_<state>_max, _entry_max and
_exit_max (the table's max includes the mode changes), and a figure must be bold (**n**) exactly
when it is over issue 19's ceiling (median 400, max 600: pil_counts.py's CEILINGS), the table's
convention for a target not met.
Prints one line per problem and "counts-table: N problem(s)"; exit status 1 when N > 0.
Standard library only.
"""
import argparse
import os
import re
import sys

HEADER = "| servo_isr on the M4F | law (18) | with a capture running | smrc_pp (any-axis law) |"
SESSIONS = ("counts.txt", "counts_capture.txt", "counts_pp.txt")
STATES = (("HOLD", "hold"), ("POSITIONING", "positioning"), ("TRACKING, SMRC engaged", "tracking_smrc"))
CEILING_MEDIAN = 400
CEILING_MAX = 600
CELL_RE = re.compile(r"^(\*\*)?(\d+)(\*\*)? / (\*\*)?(\d+)(\*\*)?$")


def read_counts(path):
    vals = {}
    for line in open(path, encoding="ascii"):
        f = line.split()
        if len(f) == 2 and not f[0].startswith("#") and f[0] != "waive":
            vals[f[0]] = int(f[1])
    return vals


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--readme", required=True)
    ap.add_argument("--counts", required=True, help="folder of counts.txt, counts_capture.txt, counts_pp.txt")
    a = ap.parse_args()
    counts = [read_counts(os.path.join(a.counts, s)) for s in SESSIONS]
    lines = open(a.readme, encoding="utf-8").read().splitlines()
    problems = []
    if HEADER not in lines:
        problems.append("%s: no table with the header %s" % (a.readme, HEADER))
        lines = []
    rows = {}
    if lines:
        for line in lines[lines.index(HEADER) + 2:]:
            if not line.startswith("|"):
                break
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    for label, key in STATES:
        if label not in rows:
            if lines:
                problems.append("%s: no row %s in the table" % (a.readme, label))
            continue
        for s, cell in enumerate(rows[label][:len(SESSIONS)]):
            m = CELL_RE.match(cell)
            if not m:
                problems.append("%s: %s, %s: '%s' is not 'median / max'" % (a.readme, label, SESSIONS[s], cell))
                continue
            c = counts[s]
            need = ["isr_%s_%s" % (key, k) for k in ("median", "max", "entry_max", "exit_max")]
            missing = [k for k in need if k not in c]
            if missing:
                problems.append("%s: %s missing" % (SESSIONS[s], ", ".join(missing)))
                continue
            median, top = c[need[0]], max(c[need[1]], c[need[2]], c[need[3]])
            shown = ((int(m.group(2)), m.group(1) is not None and m.group(3) is not None, median, CEILING_MEDIAN, "median"),
                     (int(m.group(5)), m.group(4) is not None and m.group(6) is not None, top, CEILING_MAX, "max"))
            for value, bold, stored, ceiling, what in shown:
                if value != stored:
                    problems.append("%s: %s, %s: %s %d, the stored count is %d" %
                                    (a.readme, label, SESSIONS[s], what, value, stored))
                if bold != (stored > ceiling):
                    problems.append("%s: %s, %s: %s %d is %s but %s the ceiling %d" %
                                    (a.readme, label, SESSIONS[s], what, value, "bold" if bold else "not bold",
                                     "over" if stored > ceiling else "within", ceiling))
    for p in problems:
        print(p)
    print("counts-table: %d problem(s)" % len(problems))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
