#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""MISRA C:2012 check of firmware/ and hal/ with cppcheck's misra addon (ctest cross.misra_c2012).

Runs cppcheck --addon=misra over the given paths, maps each finding to its rule, file and the
function it is in, and fails on every finding that no entry of the deviation list matches.
The deviation list (tests/cross/misra_deviations.txt) has one entry per line:

    ID  RULE  PATH-GLOB  SCOPE

ID names the deviation record in docs/misra/deviations.md; PATH-GLOB is matched against the
path relative to --root (fnmatch, '*' crosses '/'); SCOPE is '*' (everywhere in those files),
'fn:REGEX' (the enclosing function's name, full match) or 'line:REGEX' (searched in the source
line the finding points at).

--expect-rule R: succeed only if the check fails and a finding of rule R is among the unmatched
ones (proves the check rejects a new finding; ctest cross.misra_rejects_new_finding).
"""
import argparse
import collections
import fnmatch
import os
import re
import shutil
import subprocess
import sys

FINDING = re.compile(r'^(?P<file>[^:\n]+):(?P<line>\d+):(?P<id>[A-Za-z0-9_.-]+):(?P<sev>\w+):(?P<msg>.*)$')
FUNC_HEAD = re.compile(r'^[A-Za-z_][^;#]*?\b([A-Za-z_]\w*)\s*\(')


def strip_code(text):
    """Source with comments and string/char literals blanked (line structure kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(''.join('\n' if ch == '\n' else ' ' for ch in text[i:j]))
            i = j
        elif text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            j = min(j + 1, n)
            out.append(c + ' ' * (j - i - 2) + c if j - i >= 2 else c)
            i = j
        else:
            out.append(c)
            i += 1
    return ''.join(out)


class Source:
    """Lines of a file and, for each line, the function definition it lies in (or '')."""

    def __init__(self, path):
        with open(path, encoding='utf-8', errors='replace') as f:
            self.lines = f.read().split('\n')
        code = strip_code('\n'.join(self.lines)).split('\n')
        self.func = []
        depth, candidate, current = 0, '', ''
        for ln in code:
            if depth == 0:
                m = FUNC_HEAD.match(ln)
                if m:
                    candidate = m.group(1)
                elif ln.strip().endswith(';'):
                    candidate = ''
            start_fn = current
            for ch in ln:
                if ch == '{':
                    if depth == 0:
                        current = candidate
                        start_fn = start_fn or current
                    depth += 1
                elif ch == '}':
                    depth = max(depth - 1, 0)
                    if depth == 0:
                        current, candidate = '', ''
            self.func.append(start_fn or current)

    def line(self, n):
        return self.lines[n - 1] if 0 < n <= len(self.lines) else ''

    def function(self, n):
        return self.func[n - 1] if 0 < n <= len(self.func) else ''


def load_deviations(path):
    devs = []
    with open(path, encoding='utf-8') as f:
        for no, raw in enumerate(f, 1):
            text = raw.split('#', 1)[0].strip()
            if not text:
                continue
            parts = text.split(None, 3)
            if len(parts) != 4:
                sys.exit(f'{path}:{no}: expected "ID RULE PATH-GLOB SCOPE", got: {raw.strip()}')
            dev_id, rule, glob, scope = parts
            if scope == '*':
                kind, rx = 'all', None
            elif scope.startswith('fn:'):
                kind, rx = 'fn', re.compile(scope[3:])
            elif scope.startswith('line:'):
                kind, rx = 'line', re.compile(scope[5:])
            else:
                sys.exit(f'{path}:{no}: scope must be "*", "fn:REGEX" or "line:REGEX": {scope}')
            devs.append({'id': dev_id, 'rule': rule, 'glob': glob, 'kind': kind, 'rx': rx,
                         'where': f'{os.path.basename(path)}:{no}', 'used': 0})
    return devs


def matches(dev, rule, rel, src, line):
    if dev['rule'] != rule or not fnmatch.fnmatch(rel, dev['glob']):
        return False
    if dev['kind'] == 'all':
        return True
    if dev['kind'] == 'fn':
        return dev['rx'].fullmatch(src.function(line)) is not None
    return dev['rx'].search(src.line(line)) is not None


def source_stamps(paths):
    stamps = {}
    for top in paths:
        for dirpath, _, files in os.walk(top) if os.path.isdir(top) else [(os.path.dirname(top), None, [os.path.basename(top)])]:
            for name in files:
                if name.endswith(('.c', '.h')):
                    full = os.path.join(dirpath, name)
                    try:
                        st = os.stat(full)
                        stamps[full] = (st.st_mtime_ns, st.st_size)
                    except OSError:
                        pass
    return stamps


def rule_key(rule):
    return tuple(int(p) if p.isdigit() else 0 for p in rule.split('.'))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--cppcheck', required=True)
    ap.add_argument('--addon', default='misra', help='addon name, script or json')
    ap.add_argument('--deviations', required=True)
    ap.add_argument('--root', required=True, help='paths in the deviation list are relative to this')
    ap.add_argument('--build-dir', help='cppcheck build dir (wiped and made afresh)')
    ap.add_argument('--expect-rule')
    ap.add_argument('-I', dest='includes', action='append', default=[])
    ap.add_argument('-D', dest='defines', action='append', default=[])
    ap.add_argument('-U', dest='undefines', action='append', default=[])
    ap.add_argument('paths', nargs='+')
    a = ap.parse_args()

    cmd = [a.cppcheck, f'--addon={a.addon}', '--std=c11', '--language=c', '--quiet',
           '--inline-suppr', '--suppress=missingIncludeSystem',
           '--template={file}:{line}:{id}:{severity}:{message}']
    if a.build_dir:  # fresh each run (no stale results); cppcheck's dump files go there, not into the sources
        shutil.rmtree(a.build_dir, ignore_errors=True)
        os.makedirs(a.build_dir)
        cmd.append(f'--cppcheck-build-dir={a.build_dir}')
    cmd += [f'-I{i}' for i in a.includes] + [f'-D{d}' for d in a.defines] + [f'-U{u}' for u in a.undefines]
    cmd += a.paths
    # Findings are matched against the source text after the run: if a file changed while
    # cppcheck ran (an editor saving), run again so lines and findings agree.
    for _ in range(3):
        before = source_stamps(a.paths)
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if source_stamps(a.paths) == before:
            break
        print('note: sources changed during the analysis; running again')
    devs = load_deviations(a.deviations)
    root = os.path.realpath(a.root)

    sources = {}
    total = collections.Counter()
    deviated = collections.Counter()
    open_findings = []
    problems = []
    for ln in proc.stdout.splitlines():
        m = FINDING.match(ln)
        if not m:
            if ln.strip():
                problems.append(ln)
            continue
        fid = m.group('id')
        path = os.path.realpath(m.group('file'))
        rel = os.path.relpath(path, root)
        line = int(m.group('line'))
        if not fid.startswith('misra-c2012-'):
            problems.append(f'{rel}:{line}: {fid}: {m.group("msg")}')
            continue
        rule = fid[len('misra-c2012-'):]
        if path not in sources:
            sources[path] = Source(path) if os.path.exists(path) else Source(os.devnull)
        src = sources[path]
        total[rule] += 1
        dev = next((d for d in devs if matches(d, rule, rel, src, line)), None)
        if dev:
            dev['used'] += 1
            deviated[rule] += 1
        else:
            open_findings.append((rule, rel, line, src.function(line), src.line(line).strip()))

    print('MISRA C:2012 findings per rule (cppcheck misra addon), before and after the deviation list:')
    print(f'  {"rule":<7} {"found":>6} {"deviated":>9} {"open":>5}')
    for rule in sorted(total, key=rule_key):
        print(f'  {rule:<7} {total[rule]:>6} {deviated[rule]:>9} {total[rule] - deviated[rule]:>5}')
    print(f'  {"total":<7} {sum(total.values()):>6} {sum(deviated.values()):>9} {len(open_findings):>5}')
    by_id = collections.Counter()
    for d in devs:
        by_id[d['id']] += d['used']
    print('Deviation records used: ' + ', '.join(f'{k} ({v})' for k, v in sorted(by_id.items())))
    for d in devs:
        if d['used'] == 0 and not a.expect_rule:
            print(f'note: {d["where"]}: {d["id"]} {d["rule"]} {d["glob"]} matched nothing (stale entry?)')
    for rule, rel, line, fn, text in sorted(open_findings, key=lambda f: (f[1], f[2])):
        print(f'{rel}:{line}: MISRA C:2012 rule {rule} not in the deviation list'
              f' (in {fn or "file scope"}): {text}')
    for p in problems:
        print(f'cppcheck: {p}')
    failed = bool(open_findings) or bool(problems) or proc.returncode != 0
    if proc.returncode != 0:
        print(f'cppcheck exited with {proc.returncode}')
    if a.expect_rule:
        hit = any(f[0] == a.expect_rule for f in open_findings)
        print(f'expected a new finding of rule {a.expect_rule}: {"found" if hit else "NOT found"}')
        return 0 if hit else 1
    print('FAIL' if failed else 'OK: every finding is covered by a deviation record')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
