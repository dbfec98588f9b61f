#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Check the documentation's references (ctest docs.links).

For README.md, CHANGELOG.md and docs/**/*.md under --root (default: the repository):
  - every relative markdown link or image, [text](target) or ![alt](target), names an existing
    file or folder, and its #anchor (or a bare #anchor) an existing heading of the target page
    (GitHub's anchors: lower case, punctuation dropped, spaces to hyphens, -1, -2 for repeats);
  - every inline code span that is a repository path (`firmware/app/src/servo_isr.c`,
    `boards/common/`, `hal/include/hal/*.h`: it starts with a top-level folder of the
    repository) exists; a glob must match at least one file; spans with a placeholder
    (<target>, ...) are not paths. Fenced code blocks are commands, not checked.
Prints one line per problem and "docs-links: N problem(s)"; exit status 1 when N > 0.
Standard library only.
"""
import argparse
import glob
import os
import re
import sys

TOP_DIRS = ("firmware", "hal", "boards", "host_sim", "tests", "cmake", "docs", ".ci")
TOP_FILES = ("CMakeLists.txt", "CMakePresets.json", "README.md", "CHANGELOG.md", ".clang-format")

LINK_RE = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
CODE_RE = re.compile(r"(`+)(.+?)\1")
HEADING_RE = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
FENCE_RE = re.compile(r"^\s*(```|~~~)")


def doc_files(root):
    files = []
    for name in ("README.md", "CHANGELOG.md"):
        if os.path.isfile(os.path.join(root, name)):
            files.append(name)
    for path in sorted(glob.glob(os.path.join(root, "docs", "**", "*.md"), recursive=True)):
        files.append(os.path.relpath(path, root))
    return files


def prose_lines(text):
    """(line number, line) outside fenced code blocks."""
    fenced = False
    for n, line in enumerate(text.splitlines(), 1):
        if FENCE_RE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield n, line


def slug(heading):
    h = heading.strip().lower()
    h = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", h)  # a link in a heading keeps its text
    h = h.replace("`", "")
    h = re.sub(r"[^\w\- ]", "", h)
    return h.replace(" ", "-")


_anchor_cache = {}


def anchors(path):
    if path not in _anchor_cache:
        seen = {}
        out = set()
        with open(path, encoding="utf-8") as f:
            text = f.read()
        for _, line in prose_lines(text):
            m = HEADING_RE.match(line)
            if not m:
                continue
            s = slug(m.group(2))
            k = seen.get(s, 0)
            out.add(s if k == 0 else "%s-%d" % (s, k))
            seen[s] = k + 1
        for m in re.finditer(r"<a\s+(?:name|id)=\"([^\"]+)\"", text):
            out.add(m.group(1))
        _anchor_cache[path] = out
    return _anchor_cache[path]


def is_repo_path(span):
    if any(c in span for c in " <>$|,;()") or "..." in span:
        return False
    first = span.split("/", 1)[0]
    if "/" in span:
        return first in TOP_DIRS
    return span in TOP_FILES


def check_file(root, rel, problems):
    path = os.path.join(root, rel)
    with open(path, encoding="utf-8") as f:
        text = f.read()
    base = os.path.dirname(path)
    lines = dict(prose_lines(text))
    # Links may wrap across lines: scan the prose as one text (fenced blocks blanked, code spans
    # blanked so a link inside code is text), and report the line the link starts on.
    prose = "\n".join(lines.get(n, "") for n in range(1, text.count("\n") + 2))
    prose = CODE_RE.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), prose)
    for m in LINK_RE.finditer(prose):
        n = prose.count("\n", 0, m.start()) + 1
        target = m.group(1)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        dest = os.path.normpath(os.path.join(base, file_part)) if file_part else path
        if not os.path.exists(dest):
            problems.append("%s:%d: broken link '%s' (no %s)" %
                            (rel, n, target, os.path.relpath(dest, root)))
            continue
        if anchor:
            if os.path.isdir(dest) or not dest.endswith(".md"):
                problems.append("%s:%d: anchor on a non-markdown target '%s'" % (rel, n, target))
            elif anchor not in anchors(dest):
                problems.append("%s:%d: broken anchor '%s' (no such heading in %s)" %
                                (rel, n, target, os.path.relpath(dest, root)))
    for n, line in sorted(lines.items()):
        for m in CODE_RE.finditer(line):
            span = re.sub(r":\d+$", "", m.group(2).strip())
            if not is_repo_path(span):
                continue
            full = os.path.join(root, span)
            if any(c in span for c in "*?["):
                if not glob.glob(full):
                    problems.append("%s:%d: path '%s' matches nothing" % (rel, n, span))
            elif not os.path.exists(full):
                problems.append("%s:%d: path '%s' does not exist" % (rel, n, span))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.normpath(os.path.join(os.path.dirname(
        os.path.abspath(__file__)), "..", "..")))
    args = ap.parse_args()
    files = doc_files(args.root)
    problems = []
    if not files:
        problems.append("%s: no README.md, CHANGELOG.md or docs/*.md found" % args.root)
    for rel in files:
        check_file(args.root, rel, problems)
    for p in problems:
        print(p)
    print("docs-links: %d file(s), %d problem(s)" % (len(files), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
