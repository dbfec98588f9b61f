#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""axes_bench: the any-axis table of issue 17.

For every axis of the table (the pmslm plant with --axis overrides), from nothing but the plant:
identify the axis (`servo_sim identify`, order chosen by validation), then run, each with that
identified model and the design step's defaults (no per-axis tuning):
  - SMRC: `servo_sim run --law smrc` (the design step picks (18) or smrc_pp, the pole, the Q filter),
  - SMC:  the same law with N = 1 (the design's lag-1 surface),
  - PID:  `servo_sim run --law pid --pid-tuned` (gains and feed-forward from the same model by the
          rule of host_sim/sim/include/sim/pid_tune.h),
and print a markdown table of the steady error (windows 3.. of 9 periods: max |e| and RMS, um)
with the targets: SMRC max <= 10 um, RMS <= 2.5 um, RMS <= 1/4 of the tuned PID's.
Usage: axes_bench.py SERVO_SIM [--out FILE.md] [--json FILE] [--only NAME] [--plot FILE.png]
                     [--seed S]
--seed passes identify's excitation seed (default: identify's own, 7): how much of a row is the
identification's luck (docs/control-law.md has rows over seeds 1..8).
--plot writes FILE.png's data beside it (axes.dat) and draws it with gnuplot
(host_sim/plots/axes.gp): the README's figure, docs/figures/fig12_axes_rms.png.
Exit status 0 always (a benchmark reports; the note on the issue says what is met).
"""
import json
import os
import subprocess
import sys
import tempfile

# name, reference sine (amp mm, freq Hz), axis overrides (latency before ts: the plant checks
# latency < Ts as each override is applied)
AXES = [
    ("default 100 Hz", (50, 0.25), []),
    ("vel_scale x2, 100 Hz", (50, 0.25), ["vel_scale_m_s_per_v=0.1248"]),
    ("mass 6 kg, 100 Hz", (50, 0.25), ["mass_kg=6"]),
    ("latency 4 ms, 100 Hz", (50, 0.25), ["latency_s=0.004"]),
    ("current mode, 100 Hz", (50, 0.25), ["mode=1"]),
    ("1 kHz, velocity mode", (50, 0.25), ["latency_s=0.0001", "ts_s=0.001"]),
    ("1 kHz, current mode", (20, 0.5), ["latency_s=0.0001", "ts_s=0.001", "mode=1"]),
    ("10 kHz, current mode", (5, 2.0), ["latency_s=0.00002", "ts_s=0.0001", "mode=1"]),
]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr.strip()


def result_cell(v):
    """One run's table cell: max / RMS in um, or why there is none (also commission_bench's)."""
    if v is None:
        return "-"
    if "error" in v:
        return "refused: " + v["error"].split(":")[-1].strip()[:40]
    if v["max_um"] > 1e4:
        return f"diverges ({v['max_um'] / 1e3:.0f} mm)"
    return f"{v['max_um']:.1f} / {v['rms_um']:.2f}"


def axis_args(ov):
    out = []
    for a in ov:
        out += ["--axis", a]
    return out


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        return 2
    sim = args[0]
    out_md = None
    out_json = None
    only = None
    plot = None
    seed = []
    i = 1
    while i < len(args):
        if args[i] == "--out":
            out_md = args[i + 1]
            i += 2
        elif args[i] == "--json":
            out_json = args[i + 1]
            i += 2
        elif args[i] == "--seed":
            seed = ["--seed", args[i + 1]]
            i += 2
        elif args[i] == "--plot":
            plot = args[i + 1]
            i += 2
        elif args[i] == "--only":
            only = args[i + 1]
            i += 2
        else:
            print(f"axes_bench: unknown option {args[i]}", file=sys.stderr)
            return 2
    rows = []
    tmp = tempfile.mkdtemp(prefix="axes_bench_")
    for name, (amp, freq), ov in AXES:
        if only and only not in name:
            continue
        model = os.path.join(tmp, "model.txt")
        rc, so, se = run([sim, "identify", "--plant", "pmslm"] + axis_args(ov) + seed + ["--out", model])
        row = {"axis": name, "overrides": ov, "reference": f"{amp} mm {freq} Hz"}
        if rc != 0:
            row["error"] = "identify: " + se
            rows.append(row)
            continue
        fit = json.loads(so)
        row["order"] = f"({fit['na']},{fit['nb']})"
        row["zeros"] = fit.get("zeros", [])
        row["ts_s"] = fit.get("ts_s")
        n = round(1.0 / (freq * fit["ts_s"]))
        base = [sim, "run", "--scenario", "pmslm-tracking-smrc"] + axis_args(ov) + [
            "--model", model, "--reference", f"sine:{amp}:{freq}", "--N", str(n), "--periods", "9"]
        for key, extra in (("smrc", []), ("smc", ["--law", "smc"]), ("pid", ["--law", "pid", "--pid-tuned"])):
            rc, so, se = run(base + extra)
            if rc != 0:
                row[key] = {"error": se}
                continue
            d = json.loads(so)
            row[key] = {"max_um": d["steady_max_abs_e_mm"] * 1e3, "rms_um": d["steady_rms_e_mm"] * 1e3,
                        "form": d.get("form"), "pole_hz": d.get("pole_hz"), "q": d.get("q_used"),
                        "max_u_v": d.get("max_abs_u")}
        rows.append(row)
        print(json.dumps(row), file=sys.stderr)

    def cell(r, k):
        return result_cell(r.get(k))

    lines = ["| axis (pmslm `--axis`) | reference | order | SMRC law | SMRC max / RMS (um) | SMC max / RMS | "
             "tuned PID max / RMS | SMRC targets (10 / 2.5, 1/4 PID) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['axis']} | {r['reference']} | - | - | {r['error'][:60]} | | | |")
            continue
        s = r.get("smrc", {})
        law = "-"
        met = "-"
        if s and "error" not in s:
            law = "(18)" if s["form"] == "18" else f"pp, {s['pole_hz']:.0f} Hz, Q {s['q']}"
            p = r.get("pid", {})
            ok = [s["max_um"] <= 10.0, s["rms_um"] <= 2.5]
            if p and "error" not in p:
                ok.append(s["rms_um"] <= 0.25 * p["rms_um"])
            met = " ".join("yes" if x else "no" for x in ok)
        lines.append(f"| {r['axis']} | {r['reference']} | {r['order']} | {law} | {cell(r, 'smrc')} | "
                     f"{cell(r, 'smc')} | {cell(r, 'pid')} | {met} |")
    table = "\n".join(lines)
    print(table)
    if out_md:
        with open(out_md, "w") as f:
            f.write(table + "\n")
    if out_json:
        with open(out_json, "w") as f:
            json.dump(rows, f, indent=1)
    if plot:
        draw(rows, plot)
    return 0


def draw(rows, png):
    """axes.dat beside png (label, SMRC, SMC, PID steady RMS in um) and gnuplot's axes.gp."""
    dat = os.path.join(os.path.dirname(os.path.abspath(png)), "axes.dat")
    with open(dat, "w") as f:
        f.write("# axis\tSMRC_rms_um\tSMC_rms_um\tPID_rms_um\n")
        for r in rows:
            vals = []
            for k in ("smrc", "smc", "pid"):
                v = r.get(k) or {}
                vals.append("NaN" if "rms_um" not in v else "%.4g" % v["rms_um"])
            f.write("%s (%s)\t%s\n" % (r["axis"], r.get("order", "-"), "\t".join(vals)))
    plots = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "host_sim", "plots")
    plots = os.path.normpath(plots) + "/"
    rc, _, se = run(["gnuplot", "-e", "dir='%s'" % plots, "-e", "dat='%s'" % dat, "-e", "out='%s'" % png,
                     plots + "axes.gp"])
    if rc != 0:
        print("axes_bench: gnuplot: " + se, file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
