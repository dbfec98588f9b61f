#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""HAL completeness: every function declared in the HAL headers is defined by a board.

Usage: check_hal_complete.py HAL_INCLUDE_DIR BOARD_DIR [--common DIR] [--expect-missing NAME,...]

Parses the function declarations of HAL_INCLUDE_DIR/hal/*.h (top-level prototypes, comments
ignored) and looks for a non-static definition of each (NAME(...) {) in the board's *.c files
(comments and strings ignored). Each defining file must also include the header that declares
the function, so the compiler checks the signature. Exit 1 and one line per missing function.
With --common (boards/common, which is not a board): a shared module DIR/src/NAME.c counts as
one of the board's sources when a board source includes its header "board_common/NAME.h" (so
boards/common's nvm_image.c supplies hal_nvm_* to the ports that use it, and to no other).
With --expect-missing the exit status is 0 only if exactly those functions are missing (the
checker's own fixture test).
"""
import argparse
import glob
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "cmake"))
from check_portable import strip  # noqa: E402  (comments and literals blanked, lines kept)


def declarations(hal_dir):
    """{function name: header file name} of every top-level prototype in hal/*.h."""
    found = {}
    headers = sorted(glob.glob(os.path.join(hal_dir, "hal", "*.h")))
    for h in headers:
        text = strip(open(h, encoding="utf-8").read())
        text = re.sub(r"#\s*ifdef\s+__cplusplus.*?#\s*endif", "", text, flags=re.S)
        text = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("#"))
        depth, stmt = 0, []
        for c in text:
            if c == "{":
                depth += 1
            elif c == "}":
                depth -= 1
            if depth == 0 and c == ";":
                s = " ".join("".join(stmt).split())
                stmt = []
                if s.startswith("typedef") or "(" not in s or s.startswith("}"):
                    continue
                m = re.search(r"\b([A-Za-z_]\w*)\s*\(", s)
                if m:
                    found[m.group(1)] = os.path.basename(h)
            elif depth == 0 and c != "}":
                stmt.append(c)
            elif depth > 0:
                stmt = []
    return found, headers


def common_modules(board_files, common_dir):
    """The shared sources of common_dir/src that the board's files include the header of."""
    used = []
    for src in sorted(glob.glob(os.path.join(common_dir, "src", "*.c"))):
        header = "board_common/" + os.path.splitext(os.path.basename(src))[0] + ".h"
        rx = re.compile(r'^\s*#\s*include\s*"' + re.escape(header) + '"', flags=re.M)
        if any(rx.search(open(f, encoding="utf-8").read()) for f in board_files):
            used.append(src)
    return used


def definitions(board_dir, common_dir=None):
    """{function name: [files]} of non-static definitions, and {file: included headers}."""
    defs, includes = {}, {}
    files = sorted(glob.glob(os.path.join(board_dir, "**", "*.c"), recursive=True))
    local = sorted(glob.glob(os.path.join(board_dir, "**", "*.h"), recursive=True))
    if common_dir:
        files += common_modules(files + local, common_dir)
        local += sorted(glob.glob(os.path.join(common_dir, "include", "**", "*.h"), recursive=True))

    def hal_includes(path, seen):
        """hal/ headers included by path, directly or through the board's own headers."""
        if path in seen:
            return set()
        seen.add(path)
        out = set()
        for inc in re.findall(r'^\s*#\s*include\s*"([^"]+)"', open(path, encoding="utf-8").read(), flags=re.M):
            if inc.startswith("hal/"):
                out.add(inc[4:])
            else:
                for h in local:
                    if h.endswith(os.sep + inc):
                        out |= hal_includes(h, seen)
        return out

    for f in files:
        raw = open(f, encoding="utf-8").read()
        includes[f] = hal_includes(f, set())
        text = strip(raw)
        for m in re.finditer(r"\b([A-Za-z_]\w*)\s*\(([^;{}()]|\([^()]*\))*\)\s*\{", text):
            start = max(text.rfind(";", 0, m.start()), text.rfind("}", 0, m.start()), text.rfind("#", 0, m.start()))
            head = text[start + 1:m.start()]
            if re.search(r"\bstatic\b", head):
                continue
            if m.group(1) in ("if", "for", "while", "switch", "return", "sizeof"):
                continue
            defs.setdefault(m.group(1), []).append(f)
    return defs, includes, files


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("hal_include")
    ap.add_argument("board")
    ap.add_argument("--common", default=None, help="boards/common: shared modules the board includes")
    ap.add_argument("--expect-missing", default=None)
    a = ap.parse_args()
    decl, headers = declarations(a.hal_include)
    defs, includes, files = definitions(a.board, a.common)
    if not headers or len(decl) < 10:
        print(f"error: only {len(decl)} declarations found in {a.hal_include}/hal/*.h")
        return 2
    if not files:
        print(f"error: no .c files under {a.board}")
        return 2
    missing, problems = [], []
    for name, header in sorted(decl.items()):
        where = defs.get(name)
        if not where:
            missing.append(name)
            print(f"{a.board}: missing: {name} (declared in hal/{header})")
            continue
        if len(where) > 1:
            problems.append(f"{a.board}: {name} defined more than once: {', '.join(where)}")
        for f in where:
            if header not in includes[f]:
                problems.append(f"{f}: defines {name} without including \"hal/{header}\"")
    for p in problems:
        print(p)
    if a.expect_missing is not None:
        want = sorted(x for x in a.expect_missing.split(",") if x)
        ok = sorted(missing) == want and not problems
        print(f"expected missing {want}, found {sorted(missing)}: {'as expected' if ok else 'UNEXPECTED'}")
        return 0 if ok else 1
    print(f"{a.board}: {len(decl) - len(missing)} of {len(decl)} HAL functions defined "
          f"({len(headers)} headers, {len(files)} sources"
          f"{', ' + str(sum(1 for f in files if a.common and f.startswith(a.common))) + ' of them from ' + a.common if a.common else ''})")
    return 1 if missing or problems else 0


if __name__ == "__main__":
    sys.exit(main())
