#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Q filter and fractional-period benchmark (issue 12), with servo_sim run on the pmslm axis.

  qfilter_bench.py SERVO_SIM OUT_DIR [--seeds 5] [--periods 12]

For every Q filter (off, fir3, fir5, fir9), SMC (16) and the PID, at encoder noise levels 0..1
count RMS and several noise seeds of the axis (--axis seed=S), it records the steady figures of
`servo_sim run` (max |e| and the largest per-period RMS from period 3 on: the metric of the
issue's table), and the learning speed: the first period whose RMS is within 10 % of the steady
value (the median per-period RMS of the last four periods). Then the fractional periods: 0.3 Hz
(N = 333.33, read by cubic and by linear interpolation) against 0.25 Hz (N = 400) and against the
whole periods next to 0.3 Hz (N = 333 and 334), which bound what a better interpolation could
still buy.

Writes OUT_DIR/qfilter_noise.dat (gnuplot), OUT_DIR/qfilter.md (the README's tables) and prints
the tables. Deterministic: the same binary gives the same numbers (fixed seeds).
"""
import json
import os
import statistics
import subprocess
import sys

QS = ["off", "fir3", "fir5", "fir9", "fir13"]
NOISE = [0.0, 0.25, 0.5, 0.75, 1.0]


def run(exe, args):
    out = subprocess.run([exe, "run"] + args, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def figures(j):
    rms = j["rms_e_mm"]
    steady = statistics.median(rms[-4:])
    learn = next((i + 1 for i, v in enumerate(rms) if v <= 1.1 * steady), len(rms))
    return {
        "max_um": 1000.0 * j["steady_max_abs_e_mm"],
        "rms_um": 1000.0 * j["steady_rms_e_mm"],
        "learn": learn,
    }


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    exe, out_dir = sys.argv[1], sys.argv[2]
    seeds = 5
    periods = 12
    rest = sys.argv[3:]
    for i in range(0, len(rest), 2):
        if rest[i] == "--seeds":
            seeds = int(rest[i + 1])
        elif rest[i] == "--periods":
            periods = int(rest[i + 1])
        else:
            sys.exit("unknown option " + rest[i])
    os.makedirs(out_dir, exist_ok=True)
    laws = [("smrc-" + q, ["--scenario", "pmslm-tracking-smrc", "--q-filter", q]) for q in QS]
    laws += [("smc", ["--scenario", "pmslm-tracking-smc"]),
             ("pid", ["--scenario", "pmslm-tracking-smrc", "--law", "pid"])]
    res = {}
    for name, base in laws:
        for nz in NOISE:
            cells = []
            for s in range(1, seeds + 1):
                j = run(exe, base + ["--periods", str(periods), "--axis", "enc_noise_counts=%g" % nz,
                                     "--axis", "seed=%d" % s])
                cells.append(figures(j))
            res[(name, nz)] = cells

    def mean(name, nz, key):
        return statistics.mean(c[key] for c in res[(name, nz)])

    def worst(name, nz, key):
        return max(c[key] for c in res[(name, nz)])

    lines = []
    lines.append("Steady RMS (um), mean / worst of %d noise seeds, pmslm axis, r = 50 sin(2 pi 0.25 t) mm, "
                 "%d periods (steady: periods 3..%d, the largest per-period RMS):" % (seeds, periods, periods))
    lines.append("")
    lines.append("| law | " + " | ".join("noise %g count" % n for n in NOISE) + " |")
    lines.append("|---|" + "---|" * len(NOISE))
    for name, _ in laws:
        row = " | ".join("%.2f / %.2f" % (mean(name, n, "rms_um"), worst(name, n, "rms_um")) for n in NOISE)
        lines.append("| %s | %s |" % (name, row))
    lines.append("")
    lines.append("Steady max |e| (um), mean of the seeds, and learning speed (periods until the per-period RMS "
                 "is within 10 % of its steady value; mean / worst of the seeds):")
    lines.append("")
    lines.append("| law | max, noise 0 | max, noise 1 | learning, noise 0 | learning, noise 1 |")
    lines.append("|---|---|---|---|---|")
    for name, _ in laws:
        lines.append("| %s | %.2f | %.2f | %.1f / %d | %.1f / %d |" % (
            name, mean(name, 0.0, "max_um"), mean(name, 1.0, "max_um"), mean(name, 0.0, "learn"),
            worst(name, 0.0, "learn"), mean(name, 1.0, "learn"), worst(name, 1.0, "learn")))
    with open(os.path.join(out_dir, "qfilter_noise.dat"), "w") as f:
        f.write("# noise_counts " + " ".join(n for n, _ in laws) + "  (mean steady RMS, um)\n")
        for nz in NOISE:
            f.write("%g %s\n" % (nz, " ".join("%.4f" % mean(n, nz, "rms_um") for n, _ in laws)))

    # Fractional periods: 0.3 Hz (N = 333.33) against 0.25 Hz and the whole periods beside 0.3 Hz.
    lines.append("")
    lines.append("Fractional period (no encoder noise, default seed; steady max / RMS in um):")
    lines.append("")
    lines.append("| Q filter | 0.25 Hz (N = 400) | 0.3 Hz (N = 333.33), cubic | ratio of max | "
                 "0.3 Hz, linear | N = 333 (0.3003 Hz) | N = 334 (0.2994 Hz) |")
    lines.append("|---|---|---|---|---|---|---|")
    for q in QS:
        row = []
        maxes = []
        for ref, interp in [("sine:50:0.25", "cubic"), ("sine:50:0.3", "cubic"), ("sine:50:0.3", "linear"),
                            ("sine:50:%.12g" % (100.0 / 333.0), "cubic"),
                            ("sine:50:%.12g" % (100.0 / 334.0), "cubic")]:
            j = run(exe, ["--scenario", "pmslm-tracking-smrc", "--q-filter", q, "--reference", ref,
                          "--interp", interp, "--periods", str(periods)])
            f = figures(j)
            maxes.append(f["max_um"])
            row.append("%.2f / %.2f" % (f["max_um"], f["rms_um"]))
        lines.append("| %s | %s | %s | %.2f | %s | %s | %s |" % (q, row[0], row[1], maxes[1] / maxes[0], row[2],
                                                           row[3], row[4]))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out_dir, "qfilter.md"), "w") as f:
        f.write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
