#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""commission_bench: issue 18's targets, on every axis of the any-axis table (axes_bench.AXES).

For each axis, from a drive on its default parameters and nothing chosen by hand:
  1. `servo_sim commission --plant pmslm --axis ... --verify-amp A --verify-freq F --out P`
     (servoctl's commissioning in-process: excitation in HOLD, upload, fit, design, verification
     runs, SAVE); its JSON report gives the excursion of the excitation and the time it took;
  2. `servo_sim run --scenario pmslm-tracking-smrc --axis ... --params P` with the axis's reference,
     9 periods, steady windows 3.. (the same run as axes_bench's SMRC column);
  3. the any-axis baseline: `servo_sim identify` (offline, open loop) then `run --model` as
     axes_bench does.
Prints a markdown table: the commissioned order and max / RMS, the offline one, their ratios
(target <= 1.2 both), the excitation's largest excursion against its window, the simulated time
to commission and the wall time of the whole commissioning (reported, never asserted).
Usage: commission_bench.py SERVO_SIM [--out FILE.md] [--json FILE] [--only NAME]
Exit status 0 always (a benchmark reports; the note on the issue says what is met).
"""
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "axes"))
from axes_bench import AXES, axis_args, result_cell, run  # noqa: E402

WINDOW_MM = 5.0  # the excitation's default window (servoctl commission --window)


def tracking(sim, ov, amp, freq, ts_s, source):
    n = round(1.0 / (freq * ts_s))
    rc, so, se = run([sim, "run", "--scenario", "pmslm-tracking-smrc"] + axis_args(ov) + source +
                     ["--reference", f"sine:{amp}:{freq}", "--N", str(n), "--periods", "9"])
    if rc != 0:
        return {"error": se}
    d = json.loads(so)
    return {"max_um": d["steady_max_abs_e_mm"] * 1e3, "rms_um": d["steady_rms_e_mm"] * 1e3, "form": d.get("form")}


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        return 2
    sim = args[0]
    out_md = out_json = only = None
    i = 1
    while i < len(args):
        if args[i] in ("--out", "--json", "--only") and i + 1 < len(args):
            if args[i] == "--out":
                out_md = args[i + 1]
            elif args[i] == "--json":
                out_json = args[i + 1]
            else:
                only = args[i + 1]
            i += 2
        else:
            print(f"commission_bench: unknown option {args[i]}", file=sys.stderr)
            return 2
    tmp = tempfile.mkdtemp(prefix="commission_bench_")
    rows = []
    for name, (amp, freq), ov in AXES:
        if only and only not in name:
            continue
        row = {"axis": name, "overrides": ov, "reference": f"{amp} mm {freq} Hz"}
        params = os.path.join(tmp, "params.txt")
        t0 = time.monotonic()
        rc, so, se = run([sim, "commission", "--plant", "pmslm"] + axis_args(ov) +
                         ["--verify-amp", str(amp), "--verify-freq", str(freq), "--out", params])
        row["wall_s"] = time.monotonic() - t0
        try:
            rep = json.loads(so.strip().splitlines()[-1]) if so.strip() else {}
        except (json.JSONDecodeError, IndexError):
            rep = {}
        row["report"] = rep
        model = os.path.join(tmp, "model.txt")
        rc_i, so_i, se_i = run([sim, "identify", "--plant", "pmslm"] + axis_args(ov) + ["--out", model])
        ts_s = json.loads(so_i)["ts_s"] if rc_i == 0 else rep.get("rate_hz") and 1.0 / rep["rate_hz"]
        if rc_i == 0:
            fit = json.loads(so_i)
            row["offline_order"] = f"({fit['na']},{fit['nb']})"
            row["offline"] = tracking(sim, ov, amp, freq, ts_s, ["--model", model])
        if rc != 0 or rep.get("result") != "ok":
            row["error"] = rep.get("reason") or (se.splitlines()[-1] if se else f"status {rc}")
            row["stage"] = rep.get("stage")
        else:
            row["order"] = f"({rep['chosen']['na']},{rep['chosen']['nb']})"
            row["commissioned"] = tracking(sim, ov, amp, freq, ts_s, ["--params", params])
        rows.append(row)
        print(json.dumps({k: v for k, v in row.items() if k != "report"}), file=sys.stderr)

    lines = ["| axis (pmslm `--axis`) | commissioned order | max / RMS (um) | offline order | max / RMS (um) | "
             "ratio max / RMS (<= 1.2) | excursion / window (mm) | time to commission (simulated s) | wall s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rep = r.get("report", {})
        ex = rep.get("excitation", {})
        c, o = r.get("commissioned"), r.get("offline")
        ratio = "-"
        if c and o and "error" not in c and "error" not in o and o["max_um"] > 0 and o["rms_um"] > 0:
            rm, rr = c["max_um"] / o["max_um"], c["rms_um"] / o["rms_um"]
            ratio = f"{rm:.2f} / {rr:.2f} {'yes' if rm <= 1.2 and rr <= 1.2 else 'no'}"
        first = "failed at " + str(r.get("stage")) + ": " + str(r["error"])[:60] if "error" in r else r.get("order", "-")
        exc = f"{ex['excursion_mm']:.2f} / {ex['window_mm']:.0f}" if "excursion_mm" in ex else "-"
        lines.append(f"| {r['axis']} | {first} | {result_cell(c)} | {r.get('offline_order', '-')} | {result_cell(o)} | {ratio} | "
                     f"{exc} | {rep.get('seconds', float('nan')):.0f} | {r['wall_s']:.1f} |")
    table = "\n".join(lines) + "\n"
    sys.stdout.write(table)
    if out_md:
        with open(out_md, "w") as f:
            f.write(table)
    if out_json:
        with open(out_json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
