#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Show that the fault campaign fails when a firmware reaction is removed (not a ctest).

Each mutant is a copy of firmware/app/src/servo_isr.c with one reaction taken out, written under
BUILD/fault-mutants/<name>/; the campaign (tests/fault, which compiles servo_isr.c through
fault_isr_access.c from FAULT_ISR_DIR) is rebuilt on it and the fault.* ctests run. firmware/ is
never touched; at the end the tree is configured back on the firmware's own servo_isr.c.

    tests/fault/check_mutants.py BUILD     (an already configured build tree, e.g. build/h-fault)
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(ROOT, "firmware", "app", "src")

# name: (text in servo_isr.c, replacement, the scenarios expected to fail)
MUTANTS = {
    "no_amp_fault_check": ("    if (hal_drive_fault()) {", "    if (false && hal_drive_fault()) {",
                           "amp_fault_mid_track"),
    "no_overrun_check": ("    if (hal_timer_take_overrun()) {", "    if (false && hal_timer_take_overrun()) {",
                         "overrun"),
    "record_request_not_applied": (
        "    smrc_arx_record(&z->smc, z->y_mm, z->ref_k, u);\n    smrc_arx_record(&z->trk, z->y_mm, z->ref_k, u);",
        "    smrc_arx_record(&z->smc, z->y_mm, z->ref_k, u_req);\n    smrc_arx_record(&z->trk, z->y_mm, z->ref_k, u_req);",
        "amp_saturated_clamp"),
    "no_jump_check": ("            if (step > z->act.enc_jump_counts || step < -z->act.enc_jump_counts) {",
                      "            if (false) {", "encoder_jump encoder_wrap"),
    "no_following_monitor": ("    if (fabsf(z->e_mm) > z->act.follow_max_mm) {", "    if (false) {",
                             "encoder_stuck"),
    "no_soft_limit": ("    if (z->counts < z->act.pos_min_counts || z->counts > z->act.pos_max_counts) {\n"
                      "        servo_isr_fault(z, SERVO_FAULT_SOFT_LIMIT);",
                      "    if (false) {\n        servo_isr_fault(z, SERVO_FAULT_SOFT_LIMIT);", "soft_limit"),
    "watchdog_off_by_one": ("z->host_silent > z->act.host_timeout_ticks &&",
                            "z->host_silent >= z->act.host_timeout_ticks &&", "host_lost_mid_move bus_off"),
    "nan_not_refused": ("    if (smrc_arx_compute(law, y, z->ref_k, z->ref_next, &u_req) != SERVO_OK) {",
                        "    if (smrc_arx_compute(law, y, z->ref_k, z->ref_next, &u_req) != SERVO_OK && false) {",
                        "nan_ring"),
    "no_encoder_status_check": ("    if (hal_encoder_read(&counts) != HAL_ENCODER_OK) {",
                                "    if (hal_encoder_read(&counts) != HAL_ENCODER_OK && false) {",
                                "encoder_dropout"),
}


def run(cmd, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)


def campaign(build, isr_dir):
    run(["cmake", "-S", ROOT, "-B", build, "-DFAULT_ISR_DIR=" + isr_dir], check=True)
    b = run(["cmake", "--build", build, "-j2", "--target", "test_fault"])
    if b.returncode != 0:
        with open(os.path.join(isr_dir, "build.log"), "w") as f:
            f.write(b.stdout)
        return None
    t = run(["ctest", "--test-dir", build, "-R", r"^fault\."])
    # The list after the summary: failed tests, and skipped ones (DEFECT), which are not failures.
    return sorted(set(re.findall(r"^\s*\d+ - fault\.([a-z_]+)\S* \((?!Skipped)", t.stdout, re.M)))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    build = os.path.abspath(sys.argv[1])
    src = open(os.path.join(SRC, "servo_isr.c")).read()
    survived = 0
    try:
        for name, (a, b, expect) in MUTANTS.items():
            if src.count(a) != 1:
                print(f"{name}: the mutated text is no longer in servo_isr.c (update check_mutants.py)")
                survived += 1
                continue
            d = os.path.join(build, "fault-mutants", name)
            os.makedirs(d, exist_ok=True)
            with open(os.path.join(d, "servo_isr.c"), "w") as f:
                f.write(src.replace(a, b))
            failed = campaign(build, d)
            if failed is None:
                print(f"{name}: build failed (see {d}/build.log)")
                survived += 1
                continue
            missing = [s for s in expect.split() if s not in failed]
            verdict = "killed" if failed else "SURVIVED"
            survived += 0 if failed else 1
            print(f"{name}: {verdict} by {', '.join(failed) or 'nothing'}"
                  + (f" (expected also: {', '.join(missing)})" if missing else ""))
    finally:
        campaign(build, SRC)
    print(f"{len(MUTANTS) - survived} of {len(MUTANTS)} mutants killed")
    sys.exit(1 if survived else 0)


if __name__ == "__main__":
    main()
