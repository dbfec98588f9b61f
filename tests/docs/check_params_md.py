#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""docs/parameters.md is what `servo_sim params --markdown` prints (ctest docs.parameters_*).

usage: check_params_md.py SERVO_SIM FILE
Runs SERVO_SIM params --markdown and compares its output with FILE byte for byte; on a
difference prints a unified diff, the command that regenerates FILE, and exits 1.
Standard library only.
"""
import difflib
import subprocess
import sys


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    exe, path = sys.argv[1], sys.argv[2]
    run = subprocess.run([exe, "params", "--markdown"], capture_output=True, text=True)
    if run.returncode != 0:
        print("servo_sim params --markdown failed (%d): %s" % (run.returncode, run.stderr))
        return 1
    try:
        with open(path, encoding="utf-8") as f:
            committed = f.read()
    except OSError as e:
        print("%s: %s" % (path, e))
        return 1
    if committed == run.stdout:
        print("%s matches k_params" % path)
        return 0
    sys.stdout.writelines(difflib.unified_diff(
        committed.splitlines(True), run.stdout.splitlines(True), path, "servo_sim params --markdown"))
    print("\n%s differs from k_params: regenerate it with\n  %s params --markdown > %s" %
          (path, exe, path))
    return 1


if __name__ == "__main__":
    sys.exit(main())
