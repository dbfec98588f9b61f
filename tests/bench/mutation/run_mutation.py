#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Mutation testing of the firmware against the unit, app and sim suites (and servoctl's tests).

    run_mutation.py --work <dir> [--source <repo>] [--rev COMMIT] [--mutants FILE]
                    [--only ID,ID,...] [--jobs 2] [--report FILE] [--strict-baseline]

1. Copies the tree (firmware hal host_sim boards tests cmake docs .ci CMakeLists.txt
   CMakePresets.json README.md CHANGELOG.md) ONCE into <work>/src, rsync-like: a file is
   copied only when its content differs (stamped with the present time, so make rebuilds
   exactly what changed). The source tree is never
   written (with --rev the sources come from `git archive`, which only reads).
2. Configures <work>/build once (RelWithDebInfo, SERVO_SANITIZERS=OFF) and builds only the
   programs the unit, app and sim suites run, then runs the suites unmutated. A test that
   fails unmutated (someone is editing the tree) is named and left out of the run; with
   --strict-baseline, or when the failures cannot be named, the run stops there.
3. For each mutant (file, an exact snippet that must occur exactly once, its replacement):
   apply it to the copy, rebuild incrementally, run `ctest -L 'unit|app|sim' -E '^san[.]'
   --stop-on-failure`, then (when those pass) the tests of EXTRA_GTESTS (servoctl's gtest of
   the can label: `ctest -R '^Servoctl(Exe)?[.]'`), restore the file (with a fresh timestamp, so the next build recompiles it).
   Outcome: killed (a test failed), timeout (the suites ran past the limit: counted as killed,
   listed apart), survived, stillborn (the mutant does not compile: excluded from the score),
   stale (the snippet no longer matches exactly once: an error of the list, not a kill).
4. Prints score = (killed + timeout) / (total - stillborn - stale) and every survivor with its
   description; exits 1 when a mutant is stale, a build fails for another reason than the
   mutant, or the baseline fails, else 0 (the score is reported, not asserted: see --min-score).

Standard library only (python3 from /usr/bin).
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

# The docs too: the label suites check them (docs.links, which also finds .ci/run, and
# docs.parameters_match_k_params).
COPY_ITEMS = ["firmware", "hal", "host_sim", "boards", "tests", "cmake", "docs", ".ci",
              "CMakeLists.txt", "CMakePresets.json", "README.md", "CHANGELOG.md"]
SKIP_DIRS = {"build", ".git", "__pycache__"}
SUITE_DIRS = ["tests/unit", "tests/paper", "tests/sim", "tests/app", "tests/fault"]
LABEL_RE = "unit|app|sim"
# Outside those labels, the gtest programs whose tests also run (issue 16: servoctl's mutants in
# host_sim/servoctl are killed by the can label's servoctl suite, which needs no kernel CAN):
# program -> ctest name regex of its tests. Run after the label suites, same stop-on-failure.
EXTRA_GTESTS = {"test_can_servoctl": r"^Servoctl(Exe)?[.]"}
# Kill tests written for this campaign, registered in the copy's CMakeLists.txt when the
# source tree does not register them yet (the lead adds these lines to the real tree).
PENDING_GTESTS = {
    "tests/unit": ("test_mutation_kills.cpp",
                   "servo_add_gtest(test_unit_mutation_kills SOURCES test_mutation_kills.cpp "
                   "DEPENDS servo_core LABELS unit)"),
    "tests/app": ("test_mutation_kills.cpp",
                  "servo_add_gtest(test_app_mutation_kills\n  SOURCES test_mutation_kills.cpp\n"
                  "  DEPENDS servo_app_inject app_hal_fake\n  LABELS app)"),
}


def log(msg):
    print(msg, flush=True)


def sync_tree(src_root, dst_root):
    """rsync-like: copy what differs (by content, stamped now), delete what vanished."""
    copied = 0
    for item in COPY_ITEMS:
        s = os.path.join(src_root, item)
        d = os.path.join(dst_root, item)
        if os.path.isfile(s):
            copied += sync_file(s, d)
            continue
        if not os.path.isdir(s):
            continue
        seen = set()
        for dirpath, dirnames, filenames in os.walk(s):
            dirnames[:] = [x for x in dirnames if x not in SKIP_DIRS]
            rel = os.path.relpath(dirpath, s)
            tdir = os.path.normpath(os.path.join(d, rel))
            os.makedirs(tdir, exist_ok=True)
            seen.add(tdir)
            for f in filenames:
                seen.add(os.path.join(tdir, f))
                copied += sync_file(os.path.join(dirpath, f), os.path.join(tdir, f))
        for dirpath, dirnames, filenames in os.walk(d, topdown=False):
            for f in filenames:
                p = os.path.join(dirpath, f)
                if p not in seen:
                    os.remove(p)
            if os.path.normpath(dirpath) not in seen:
                shutil.rmtree(dirpath, ignore_errors=True)
    return copied


def sync_file(s, d):
    try:
        ss = os.stat(s)
        ds = os.stat(d)
        if ss.st_size == ds.st_size:
            with open(s, "rb") as a, open(d, "rb") as b:
                if a.read() == b.read():
                    return 0
    except FileNotFoundError:
        pass
    os.makedirs(os.path.dirname(d), exist_ok=True)
    shutil.copyfile(s, d)
    shutil.copymode(s, d)
    touch_now(d)  # never back in time: an older stamp than the objects would not rebuild
    return 1


# This campaign's own files: taken from the working tree even with --rev (they may be new).
OVERLAY = ["tests/bench", "tests/unit/test_mutation_kills.cpp", "tests/app/test_mutation_kills.cpp"]


def export_rev(src_root, rev, dest):
    """The tree at a commit (read-only: git archive), plus this campaign's files as they are."""
    shutil.rmtree(dest, ignore_errors=True)
    os.makedirs(dest)
    items = [i for i in COPY_ITEMS]
    arch = subprocess.run(["git", "-C", src_root, "archive", "--format=tar", rev, "--"] + items,
                          stdout=subprocess.PIPE, check=True).stdout
    subprocess.run(["tar", "-x", "-C", dest], input=arch, check=True)
    for item in OVERLAY:
        s = os.path.join(src_root, item)
        d = os.path.join(dest, item)
        if os.path.isdir(s):
            shutil.rmtree(d, ignore_errors=True)
            shutil.copytree(s, d, ignore=shutil.ignore_patterns("__pycache__"))
        elif os.path.isfile(s):
            shutil.copy2(s, d)


def register_pending(copy_root):
    """Register the campaign's kill tests in the copy when the tree does not yet."""
    added = []
    for folder, (src, line) in PENDING_GTESTS.items():
        cm = os.path.join(copy_root, folder, "CMakeLists.txt")
        if not os.path.exists(os.path.join(copy_root, folder, src)) or not os.path.exists(cm):
            continue
        with open(cm) as f:
            text = f.read()
        if src in text:
            continue
        with open(cm, "a") as f:
            f.write("\n# added by run_mutation.py (copy only)\n" + line + "\n")
        added.append(folder + "/" + src)
    return added


def suite_targets(copy_root):
    """Executables the unit/app/sim suites run: gtest programs of those labels, servo_sim,
    and any other program the suite folders build."""
    targets = {"servo_sim"} | set(EXTRA_GTESTS)
    for folder in SUITE_DIRS:
        cm = os.path.join(copy_root, folder, "CMakeLists.txt")
        if not os.path.exists(cm):
            continue
        with open(cm) as f:
            text = f.read()
        for m in re.finditer(r"servo_add_gtest\(\s*(\w+)(.*?)\)", text, re.S):
            lab = re.search(r"LABELS\s+(\w+)", m.group(2))
            if lab is None or re.fullmatch(LABEL_RE, lab.group(1)):
                targets.add(m.group(1))
        for m in re.finditer(r"(?:add_executable|servo_add_program)\(\s*(\w+)", text):
            targets.add(m.group(1))
    return sorted(targets)


def run(cmd, cwd=None, timeout=None):
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=timeout, text=True, errors="replace")
        return p.returncode, p.stdout, time.time() - t0
    except subprocess.TimeoutExpired as e:
        out = e.stdout if isinstance(e.stdout, str) else (e.stdout or b"").decode(errors="replace")
        return None, out, time.time() - t0


def build(build_dir, targets, jobs):
    return run(["cmake", "--build", build_dir, "-j", str(jobs), "--target"] + targets)


def not_built(build_dir):
    rc, out, _ = run(["ctest", "--test-dir", build_dir, "-N", "-L", LABEL_RE, "-E", r"^san[.]"])
    return sorted(set(re.findall(r"Test\s+#\d+:\s+(\w+?)_NOT_BUILT", out)))


def missing_programs(build_dir):
    """Programs of the label suites' tests that are not built yet, wherever their folder (a
    test of the unit label outside SUITE_DIRS, e.g. cross.can_bit_timing): the test command's
    executable under build_dir that does not exist, named by its file name (the target)."""
    _, out, _ = run(["ctest", "--test-dir", build_dir, "-N", "-V", "-L", LABEL_RE, "-E",
                     r"^san[.]"])
    root = os.path.realpath(build_dir) + os.sep
    found = set()
    for m in re.finditer(r"(?:Test command: |Could not find executable )(\S+)", out):
        exe = m.group(1).strip('"')
        if os.path.realpath(exe).startswith(root) and not os.path.exists(exe):
            found.add(os.path.basename(exe))
    return sorted(found)


def cmake_re_literal(name):
    return "".join(c if (c.isalnum() or c == "_") else "[" + c + "]" for c in name)


EXCLUDE = [r"^san[.]"]


def folder_programs(build_dir, copy_root):
    """Targets the suite folders define, as their generated Makefiles list them (a folder may
    name its executables through variables the parser above cannot read), less the gtest
    programs of other labels, the sanitized copies and CMake's own targets."""
    other = set()
    for folder in SUITE_DIRS:
        cm = os.path.join(copy_root, folder, "CMakeLists.txt")
        if os.path.exists(cm):
            with open(cm) as f:
                for m in re.finditer(r"servo_add_gtest\(\s*(\w+)(.*?)\)", f.read(), re.S):
                    lab = re.search(r"LABELS\s+(\w+)", m.group(2))
                    if lab is not None and not re.fullmatch(LABEL_RE, lab.group(1)):
                        other.add(m.group(1))
    found = set()
    for folder in SUITE_DIRS:
        d = os.path.join(build_dir, folder)
        if not os.path.exists(os.path.join(d, "Makefile")):
            continue
        p = subprocess.run(["make", "-C", d, "help"], stdout=subprocess.PIPE,
                           stderr=subprocess.DEVNULL, text=True)
        for name in re.findall(r"^\.\.\. (\S+)$", p.stdout, re.M):
            if "." in name or "/" in name or name.endswith("_san") or name in other or name in (
                    "all", "clean", "depend", "edit_cache", "rebuild_cache", "test", "install",
                    "list_install_components"):
                continue
            found.add(name)
    return sorted(found)


def ctest(build_dir, jobs, timeout, extra=()):
    t0 = time.time()
    rc, out, dt = run(["ctest", "--test-dir", build_dir, "-L", LABEL_RE, "-E", "|".join(EXCLUDE),
                       "-j", str(jobs), "--stop-on-failure", "--timeout", "300", "--no-tests=error"]
                      + list(extra), timeout=timeout)
    if rc != 0 or not EXTRA_GTESTS:
        return rc, out, dt
    left = None if timeout is None else max(1.0, timeout - (time.time() - t0))
    rc2, out2, _ = run(["ctest", "--test-dir", build_dir, "-R", "|".join(EXTRA_GTESTS.values()),
                        "-E", "|".join(EXCLUDE), "-j", str(jobs), "--stop-on-failure",
                        "--timeout", "300", "--no-tests=error"] + list(extra), timeout=left)
    return rc2, out + out2, time.time() - t0


def failed_tests(out):
    names = re.findall(r"Test\s+#\d+:\s+(\S+)\s+\.+\s*\*{0,3}(?:Failed|Exception|Timeout|"
                       r"Not Run|SEGFAULT|Subprocess aborted|Child aborted)", out)
    if not names:
        names = re.findall(r"\d+ - (\S+) \(", out)
    return names


def load_mutants(path):
    with open(path) as f:
        data = json.load(f)
    ids = set()
    for m in data:
        for k in ("id", "file", "from", "to", "what"):
            if k not in m:
                raise SystemExit("mutant %r lacks '%s'" % (m.get("id"), k))
        if m["id"] in ids:
            raise SystemExit("duplicate mutant id " + m["id"])
        ids.add(m["id"])
        if m["from"] == m["to"]:
            raise SystemExit("mutant %s changes nothing" % m["id"])
    return data


def touch_now(path):
    now = time.time()
    os.utime(path, (now, now))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--source", default=os.path.normpath(os.path.join(here, "..", "..", "..")))
    ap.add_argument("--work", help="where the copy is built (required unless --check-anchors)")
    ap.add_argument("--check-anchors", action="store_true",
                    help="only check that every mutant's snippet occurs exactly once in --source "
                         "(the list is current: exit status 1 and the stale ones named otherwise)")
    ap.add_argument("--mutants", default=os.path.join(here, "mutants.json"))
    ap.add_argument("--only", default="", help="comma-separated mutant ids")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", default="", help="write the results as JSON here")
    ap.add_argument("--min-score", type=float, default=0.0)
    ap.add_argument("--rev", default="",
                    help="take the sources from this commit (git archive, read-only) instead of "
                         "the working tree; the campaign's own files still come from the tree")
    ap.add_argument("--strict-baseline", action="store_true",
                    help="stop when a test fails unmutated (default: exclude it and warn)")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the unmutated suite run (the build still runs)")
    a = ap.parse_args()
    # SIGTERM unwinds like an exception, so the mutated file is restored (finally below).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    src_root = os.path.realpath(a.source)
    if a.check_anchors:
        stale = []
        for m in load_mutants(a.mutants):
            try:
                with open(os.path.join(src_root, m["file"])) as f:
                    hits = f.read().count(m["from"])
            except FileNotFoundError:
                hits = -1
            if hits != 1:
                stale.append("%s: %s: %s" % (m["id"], m["file"], "no such file" if hits < 0 else
                                             "snippet found %d times" % hits))
        for line in stale:
            print("stale: " + line)
        print("mutants=%d stale=%d" % (len(load_mutants(a.mutants)), len(stale)))
        return 1 if stale else 0
    if not a.work:
        raise SystemExit("--work is required")
    work = os.path.realpath(a.work)
    if work == src_root or work.startswith(src_root + os.sep) and \
            not os.path.relpath(work, src_root).split(os.sep)[0] == "build":
        raise SystemExit("--work must be outside the source tree (or under its build/)")
    copy_root = os.path.join(work, "src")
    build_dir = os.path.join(work, "build")
    mutants = load_mutants(a.mutants)
    if a.only:
        want = set(a.only.split(","))
        unknown = want - {m["id"] for m in mutants}
        if unknown:
            raise SystemExit("--only: no mutant " + ", ".join(sorted(unknown)))
        mutants = [m for m in mutants if m["id"] in want]
    t_start = time.time()

    os.makedirs(copy_root, exist_ok=True)
    tree = src_root
    if a.rev:
        tree = os.path.join(work, "rev")
        export_rev(src_root, a.rev, tree)
        log("mutation: sources from commit %s (+ this campaign's files from the working tree)"
            % a.rev)
    n = sync_tree(tree, copy_root)
    added = register_pending(copy_root)
    log("mutation: %d files copied into %s%s" % (n, copy_root,
        (" (registered in the copy: %s)" % ", ".join(added)) if added else ""))

    if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")) or added or n:
        rc, out, _ = run(["cmake", "-S", copy_root, "-B", build_dir,
                          "-DCMAKE_BUILD_TYPE=RelWithDebInfo", "-DSERVO_SANITIZERS=OFF",
                          "-DSERVO_REQUIRE_ALL=OFF"])
        if rc != 0:
            log(out)
            raise SystemExit("mutation: configure failed")
    targets = suite_targets(copy_root)
    rc, out, dt = build(build_dir, targets, a.jobs)
    if rc != 0:
        log(out[-6000:])
        raise SystemExit("mutation: the unmutated tree does not build (firmware being edited? "
                         "retry in a few minutes)")
    missing = sorted((set(not_built(build_dir)) | set(folder_programs(build_dir, copy_root)) |
                      set(missing_programs(build_dir))) - set(targets))
    if missing:
        targets = sorted(set(targets) | set(missing))
        rc, out, dt = build(build_dir, targets, a.jobs)
        if rc != 0:
            log(out[-6000:])
            raise SystemExit("mutation: building %s failed" % missing)
    log("mutation: baseline built (%.0f s): %s" % (dt, " ".join(targets)))

    suite_limit = 600.0
    baseline_failures = []
    if not a.no_baseline:
        # Without --stop-on-failure: every test that fails unmutated is known before the run.
        for attempt in range(2):
            rc, out, _ = run(["ctest", "--test-dir", build_dir, "-L", LABEL_RE, "-E",
                              "|".join(EXCLUDE), "-j", str(a.jobs), "--timeout", "300"],
                             timeout=1800)
            if EXTRA_GTESTS:
                rc2, out2, _ = run(["ctest", "--test-dir", build_dir, "-R",
                                    "|".join(EXTRA_GTESTS.values()), "-E", "|".join(EXCLUDE),
                                    "-j", str(a.jobs), "--timeout", "300"], timeout=1800)
                rc, out = (rc if rc != 0 else rc2), out + out2
            if rc == 0:
                break
            ft = failed_tests(out)
            if not ft or a.strict_baseline:
                log(out[-6000:])
                raise SystemExit("mutation: the unmutated suites fail (%s); nothing to conclude"
                                 % ", ".join(ft[:5]))
            baseline_failures += ft
            EXCLUDE.append("^(" + "|".join(cmake_re_literal(t) for t in ft) + ")$")
            log("mutation: WARNING: fails unmutated, excluded from this run: " + ", ".join(ft))
        rc, out, dt = ctest(build_dir, a.jobs, 1800)
        if rc != 0:
            log(out[-6000:])
            raise SystemExit("mutation: the unmutated suites fail (%s); nothing to conclude"
                             % ", ".join(failed_tests(out)[:5]))
        m = re.search(r"tests passed, 0 tests failed out of (\d+)", out)
        log("mutation: baseline passes: %s tests in %.1f s" % (m.group(1) if m else "?", dt))
        suite_limit = max(120.0, 6.0 * dt)

    results = []
    for i, m in enumerate(mutants, 1):
        path = os.path.join(copy_root, m["file"])
        rec = {"id": m["id"], "file": m["file"], "what": m["what"]}
        t0 = time.time()
        try:
            with open(path) as f:
                orig = f.read()
        except FileNotFoundError:
            orig = None
        hits = orig.count(m["from"]) if orig is not None else 0
        if hits != 1:
            rec["outcome"] = "stale"
            rec["detail"] = "snippet found %d times" % hits if orig is not None else "no such file"
            results.append(rec)
            log("[%2d/%d] %-24s STALE (%s)" % (i, len(mutants), m["id"], rec["detail"]))
            continue
        mutated = orig.replace(m["from"], m["to"], 1)
        try:
            with open(path, "w") as f:
                f.write(mutated)
            touch_now(path)
            rc, out, bdt = build(build_dir, targets, a.jobs)
            if rc != 0:
                rel = m["file"]
                mine = (os.path.basename(rel) + ":") in out and "error" in out
                rec["outcome"] = "stillborn" if mine else "build_error"
                errs = [l for l in out.splitlines() if "error" in l][:3]
                rec["detail"] = " | ".join(errs)[:400]
            else:
                rc, out, tdt = ctest(build_dir, a.jobs, suite_limit)
                if rc is None:
                    rec["outcome"] = "timeout"
                    rec["detail"] = "suites ran past %.0f s" % suite_limit
                elif rc != 0:
                    rec["outcome"] = "killed"
                    ft = failed_tests(out)
                    rec["detail"] = "by " + (", ".join(ft[:3]) if ft else "ctest rc %d" % rc)
                else:
                    rec["outcome"] = "survived"
                    mm = re.search(r"out of (\d+)", out)
                    rec["detail"] = "%s tests passed" % (mm.group(1) if mm else "all")
        finally:
            with open(path, "w") as f:
                f.write(orig)
            touch_now(path)
        rec["seconds"] = round(time.time() - t0, 1)
        results.append(rec)
        log("[%2d/%d] %-24s %-10s %5.1f s  %s" % (i, len(mutants), m["id"],
            rec["outcome"].upper(), rec["seconds"], rec.get("detail", "")))

    # Leave the copy's build matching the unmutated sources.
    build(build_dir, targets, a.jobs)

    count = {k: sum(1 for r in results if r["outcome"] == k)
             for k in ("killed", "timeout", "survived", "stillborn", "stale", "build_error")}
    denom = len(results) - count["stillborn"] - count["stale"] - count["build_error"]
    score = (count["killed"] + count["timeout"]) / denom if denom > 0 else 0.0
    wall = time.time() - t_start
    log("")
    log("mutation score: %d / %d = %.1f %% killed (%d mutants: %d killed, %d timeout, "
        "%d survived, %d stillborn, %d stale, %d build errors); wall time %.0f s"
        % (count["killed"] + count["timeout"], denom, 100.0 * score, len(results),
           count["killed"], count["timeout"], count["survived"], count["stillborn"],
           count["stale"], count["build_error"], wall))
    if baseline_failures:
        log("  (excluded: failing unmutated: %s)" % ", ".join(baseline_failures))
    for k in ("survived", "stillborn", "stale", "build_error", "timeout"):
        for r in results:
            if r["outcome"] == k:
                log("  %-10s %-24s %s: %s" % (k.upper(), r["id"], r["file"], r["what"]))
    if a.report:
        with open(a.report, "w") as f:
            json.dump({"score": score, "counts": count, "wall_s": round(wall, 1),
                       "baseline_failures": baseline_failures,
                       "results": results}, f, indent=1)
    if count["stale"] or count["build_error"]:
        return 1
    if score < a.min_score:
        log("mutation: score below --min-score %.3f" % a.min_score)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
