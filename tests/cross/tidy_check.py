#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""clang-tidy over firmware/ and hal/ (ctest cross.clang_tidy).

Runs clang-tidy with firmware/.clang-tidy (every enabled check an error) on every .c file under
the given directories, once per configuration (-D sets given with --config, ';'-separated), with
explicit flags (C11, -ffp-contract=off, -Wfloat-conversion, the include directories); the
headers of firmware/ and hal/ are checked through the sources that include them. Prints the
findings per check and fails on any, except those the pending list names:

    ID  CHECK  PATH-GLOB  SCOPE        (SCOPE: '*' | line:REGEX on the finding's source line)

The pending list is for findings in code another change owns at the moment (each entry says
whose fix removes it); it is empty when nothing is pending. A compile error is never pending.
"""
import argparse
import collections
import fnmatch
import os
import re
import subprocess
import sys

DIAG = re.compile(r'^(?P<file>[^:\n]+):(?P<line>\d+):(?P<col>\d+): (?P<sev>error|warning): (?P<msg>.*?)(?: \[(?P<checks>[^\]]+)\])?$')


def load_pending(path):
    out = []
    if not path or not os.path.exists(path):
        return out
    with open(path, encoding='utf-8') as f:
        for no, raw in enumerate(f, 1):
            text = raw.split('#', 1)[0].strip()
            if not text:
                continue
            parts = text.split(None, 3)
            if len(parts) != 4 or not (parts[3] == '*' or parts[3].startswith('line:')):
                sys.exit(f'{path}:{no}: expected "ID CHECK PATH-GLOB *|line:REGEX": {raw.strip()}')
            rx = None if parts[3] == '*' else re.compile(parts[3][5:])
            out.append({'id': parts[0], 'check': parts[1], 'glob': parts[2], 'rx': rx, 'used': 0})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--clang-tidy', required=True)
    ap.add_argument('--config-file', required=True)
    ap.add_argument('--root', required=True)
    ap.add_argument('--pending')
    ap.add_argument('--config', action='append', default=[],
                    help="a configuration: ';'-separated defines (repeatable; '' is the plain build)")
    ap.add_argument('-I', dest='includes', action='append', default=[])
    ap.add_argument('--expect-check', help='succeed only if a finding of this check is reported')
    ap.add_argument('dirs', nargs='+')
    a = ap.parse_args()

    root = os.path.realpath(a.root)
    sources = []
    for d in a.dirs:
        if os.path.isfile(d):
            sources.append(d)
            continue
        for dirpath, _, files in os.walk(d):
            sources += [os.path.join(dirpath, n) for n in sorted(files) if n.endswith('.c')]
    sources.sort()
    configs = a.config or ['']
    flags = ['-std=c11', '-ffp-contract=off', '-Wfloat-conversion'] + [f'-I{i}' for i in a.includes]
    pending = load_pending(a.pending)

    seen = set()
    per_check = collections.Counter()
    failures, pended = [], []
    tool_failed = []
    for cfg in configs:
        defs = [f'-D{x}' for x in cfg.split(';') if x]
        for src in sources:
            cmd = [a.clang_tidy, '--quiet', f'--config-file={a.config_file}', '--warnings-as-errors=*', src, '--'] + flags + defs
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            found_here = False
            for ln in p.stdout.splitlines():
                m = DIAG.match(ln)
                if not m:
                    continue
                found_here = True
                path = os.path.realpath(m.group('file'))
                rel = os.path.relpath(path, root)
                line = int(m.group('line'))
                checks = [c for c in (m.group('checks') or 'clang-diagnostic-error').split(',')
                          if c and not c.startswith('-warnings-as-errors')]
                check = checks[0] if checks else 'clang-diagnostic-error'
                key = (rel, line, m.group('col'), check)
                if key in seen:
                    continue
                seen.add(key)
                per_check[check] += 1
                try:
                    with open(path, encoding='utf-8', errors='replace') as f:
                        text = f.read().split('\n')[line - 1]
                except (OSError, IndexError):
                    text = ''
                item = f'{rel}:{line}: [{check}] {m.group("msg")}' + (f' (with {cfg})' if cfg else '')
                hit = None
                if check != 'clang-diagnostic-error':
                    hit = next((e for e in pending if e['check'] == check and fnmatch.fnmatch(rel, e['glob'])
                                and (e['rx'] is None or e['rx'].search(text))), None)
                if hit:
                    hit['used'] += 1
                    pended.append(f'{item}  -> pending {hit["id"]}')
                else:
                    failures.append(item)
            if p.returncode != 0 and not found_here:
                tool_failed.append(f'{src}: clang-tidy exited {p.returncode}: {p.stderr.strip()[-400:]}')

    print(f'clang-tidy: {len(sources)} sources x {len(configs)} configuration(s); findings per check:')
    for c, n in sorted(per_check.items()):
        print(f'  {c:<60} {n}')
    print(f'  total {sum(per_check.values())}, pending {len(pended)}, open {len(failures)}')
    for x in pended:
        print('pending: ' + x)
    for e in pending:
        if e['used'] == 0 and not a.expect_check:
            print(f'note: pending entry {e["id"]} {e["check"]} {e["glob"]} matched nothing: remove it')
    for x in failures:
        print('error: ' + x)
    for x in tool_failed:
        print('error: ' + x)
    if a.expect_check:
        ok = any(f'[{a.expect_check}]' in x for x in failures)
        print(f'expected a finding of {a.expect_check}: {"found" if ok else "NOT found"}')
        return 0 if ok else 1
    ok = not failures and not tool_failed
    print('OK: clean' if ok else 'FAIL')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
