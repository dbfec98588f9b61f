#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Flash and RAM use of an image, and the worst stack depth of a call tree.

Usage: stack_depth.py --root FUNC [--indirect CALLER=GLOB]... [--background FUNC]
                      [--elf ELF [--size SIZE --objdump OBJDUMP --nm NM] [--vector OFFSET=SYMBOL]...]
                      [--out FILE] [--frame BYTES] DIR...

With --elf, also the image's flash and RAM use and, for each --vector, that the vector table's
word at OFFSET holds SYMBOL's address with the Thumb bit.

Reads every GCC call-graph file (*.ci, from -fcallgraph-info=su) under the DIRs: each defined
function's own frame ("N bytes (static)") and its call edges. The depth of FUNC is its frame plus
the deepest callee, recursively; --frame adds the exception entry frame (a Cortex-M4F pushes 26
words, 104 bytes, when the interrupted code has an active FP context). An indirect call is
resolved only by --indirect CALLER=GLOB: its targets are every function whose call-graph title
(file:name for a static function) matches GLOB, e.g. a transition table's actions. Exit status 1
when the tree has a cycle (recursion), an unresolved indirect call, a dynamic frame, or a
callee found neither in the DIRs nor in the image. A callee with no .ci file (libgcc's and
newlib's routines: __aeabi_ldivmod, __aeabi_f2lz and the soft double code behind it, memcpy) is
read from the image's disassembly (--elf): its pushes (push, stmdb sp!, vpush, strd/str
[sp, #-n]!, sub sp) plus its deepest bl/b target, recursively.

Whole-program optimisation (-flto) generates the code at the link, in partitions whose call
graphs (*.ltrans.ci, the link's -fcallgraph-info and -dumpdir) title every function
"PARTITION.ltransN.o:name": the partition is dropped, and a function is also matched by GLOB as
"file:name" with the file its label gives (so "*/servo_mode.c:act_*" finds the table's actions
either way). GCC's copies of a function (name.constprop.0, name.isra.0, name.lto_priv.0,
name.part.0) hold its calls: --indirect CALLER, --root and --background name them too (a root
by its plain name when that is not defined, provided one copy only is).
"""
import argparse
import fnmatch
import os
import re
import subprocess
import sys

DISASM_FN = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
DISASM_INS = re.compile(r"^\s*[0-9a-f]+:\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)\s*(.*)$")
REGLIST = re.compile(r"\{([^}]*)\}")


def reg_count(lst):
    n = 0
    for part in lst.split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = part.split("-")
            n += int(re.sub(r"\D", "", hi)) - int(re.sub(r"\D", "", lo)) + 1
        elif part:
            n += 1
    return n


def disassembly(objdump, elf):
    """{function: (bytes pushed or reserved, {callees})} from the image's own code: for the
    runtime library's routines, which have no .ci file."""
    out = subprocess.run([objdump, "-d", elf], check=True, capture_output=True, text=True).stdout
    funcs, cur = {}, None
    for line in out.splitlines():
        m = DISASM_FN.match(line)
        if m:
            cur = m.group(2)
            funcs[cur] = [0, set()]
            continue
        m = DISASM_INS.match(line)
        if not m or cur is None:
            continue
        op, args = m.group(1), m.group(2)
        base = op.split(".")[0]
        if base == "push" or (base == "stmdb" and args.startswith("sp!")):
            funcs[cur][0] += 4 * reg_count(REGLIST.search(args).group(1))
        elif base == "vpush":
            lst = REGLIST.search(args).group(1)
            funcs[cur][0] += (8 if "d" in lst else 4) * reg_count(lst)
        elif base == "sub" and re.match(r"sp,\s*(sp,\s*)?#\d+", args):
            funcs[cur][0] += int(re.search(r"#(\d+)", args).group(1))
        elif base in ("strd", "str") and re.search(r"\[sp, #-(\d+)\]!", args):
            funcs[cur][0] += int(re.search(r"\[sp, #-(\d+)\]!", args).group(1))
        elif base == "blx" and "<" not in args:
            funcs[cur][1].add("__indirect_call")  # a call through a register
        elif base in ("bl", "b", "blx") and re.search(r"<([^>+]+)>", args):
            t = re.search(r"<([^>+]+)>", args).group(1)
            if t != cur:
                funcs[cur][1].add(t)
    return {k: (v[0], v[1]) for k, v in funcs.items()}


NODE = re.compile(r'node:\s*\{\s*title:\s*"([^"]+)"\s*label:\s*"([^"]*)"')
EDGE = re.compile(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"')
FRAME = re.compile(r"\\n(\d+) bytes \(([a-z,]+)\)")
LTRANS = re.compile(r"^.*\.ltrans\d+\.o:")
WHERE = re.compile(r"^([^\\]+)\\n([^\\:]+):\d+:\d+")


def base(name):
    """A function's name without GCC's copy suffixes (name.constprop.0 -> name)."""
    return name.split(".")[0]


def load(dirs):
    """frames, kinds, edges, and where: a function's other title for GLOB ("file:name", from the
    label of a link-time partition's node; the title itself otherwise)."""
    frames, kinds, edges, where = {}, {}, {}, {}
    for d in dirs:
        for root, _, files in os.walk(d):
            for f in files:
                if not f.endswith(".ci"):
                    continue
                text = open(os.path.join(root, f), encoding="utf-8", errors="replace").read()
                for title, label in NODE.findall(text):
                    if LTRANS.match(title):
                        title = LTRANS.sub("", title)
                        w = WHERE.match(label)
                        if w:
                            where[title] = "%s:%s" % (w.group(2), base(w.group(1)))
                    m = FRAME.search(label)
                    if m:
                        n = int(m.group(1))
                        if n >= frames.get(title, -1):
                            frames[title], kinds[title] = n, m.group(2)
                for src, dst in EDGE.findall(text):
                    edges.setdefault(LTRANS.sub("", src), set()).add(LTRANS.sub("", dst))
    return frames, kinds, edges, where


def resolve(name, frames):
    """name itself, or its one copy (main -> main.isra.0) when only that is defined."""
    if name in frames:
        return name
    copies = [t for t in frames if base(t) == name]
    return copies[0] if len(copies) == 1 else name


def worst(root, frames, kinds, edges, problems, indirect, lib, where):
    memo = {}

    def depth(fn, stack):
        if fn in stack:
            problems.append("recursion: " + " > ".join(stack + [fn]))
            return 0, [fn]
        if fn in memo:
            return memo[fn]
        if fn == "__indirect_call":
            caller = stack[-1]
            globs = indirect.get(caller) or indirect.get(base(caller), ())
            targets = sorted(t for t in frames for g in globs
                             if fnmatch.fnmatchcase(t, g) or fnmatch.fnmatchcase(where.get(t, t), g))
            if not targets:
                problems.append("indirect call from " + caller)
                return 0, [fn]
            best, path = 0, []
            for t in targets:
                d, p = depth(t, stack)
                if d > best:
                    best, path = d, p
            return best, ["(indirect)"] + path
        if fn not in frames and fn in lib:
            own, callees = lib[fn]
            best, path = 0, []
            for c in sorted(callees):
                d, p = depth(c, stack + [fn])
                if d > best:
                    best, path = d, p
            memo[fn] = (own + best, [fn + " (library)"] + path)
            return memo[fn]
        if fn not in frames:
            problems.append("no stack figure for %s (called from %s)" % (fn, stack[-1] if stack else "-"))
            return 0, [fn + " (unknown)"]
        if kinds[fn] != "static" and "bounded" not in kinds[fn]:
            problems.append("dynamic frame in " + fn)
        best, path = 0, []
        for c in sorted(edges.get(fn, ())):
            d, p = depth(c, stack + [fn])
            if d > best:
                best, path = d, p
        memo[fn] = (frames[fn] + best, [fn] + path)
        return memo[fn]

    return depth(root, [])


def check_vectors(objdump, nm, elf, specs, problems):
    """Each OFFSET=SYMBOL: the word at OFFSET of .isr_vector is SYMBOL's address | 1 (Thumb)."""
    dump = subprocess.run([objdump, "-s", "-j", ".isr_vector", elf], check=True, capture_output=True,
                          text=True).stdout
    data = bytearray()
    for line in dump.splitlines():
        fields = line.strip().split("  ")[0].split()  # address, up to 4 words; ASCII after 2 spaces
        if len(fields) >= 2 and all(re.fullmatch(r"[0-9a-f]+", f) for f in fields):
            data += bytes.fromhex("".join(fields[1:]))
    syms = {}
    for line in subprocess.run([nm, elf], check=True, capture_output=True, text=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16)
    for spec in specs:
        off_s, _, sym = spec.partition("=")
        off = int(off_s, 0)
        if off + 4 > len(data) or sym not in syms:
            problems.append("vector %s: no word at that offset or no symbol %s" % (off_s, sym))
            continue
        word = int.from_bytes(data[off:off + 4], "little")
        if word != (syms[sym] | 1):
            problems.append("vector %s is 0x%08x, not %s (0x%08x | 1)" % (off_s, word, sym, syms[sym]))
    return len(data)


def sizes(size_tool, elf):
    out = subprocess.run([size_tool, "-A", elf], check=True, capture_output=True, text=True).stdout
    sec = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0].startswith(".") and parts[1].isdigit():
            sec[parts[0]] = int(parts[1])
    flash = sum(sec.get(s, 0) for s in (".isr_vector", ".text", ".ARM.exidx", ".data"))
    ram = sum(sec.get(s, 0) for s in (".data", ".bss", ".stack"))
    return flash, ram, sec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--elf")
    ap.add_argument("--size", default="arm-none-eabi-size")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--vector", action="append", default=[], help="OFFSET=SYMBOL in .isr_vector")
    ap.add_argument("--out")
    ap.add_argument("--frame", type=int, default=104)
    ap.add_argument("--indirect", action="append", default=[])
    ap.add_argument("--background", help="the background's root (main): its depth + the ISR's = the stack need")
    ap.add_argument("dirs", nargs="+")
    a = ap.parse_args()
    frames, kinds, edges, where = load(a.dirs)
    a.root = resolve(a.root, frames)
    if a.background:
        a.background = resolve(a.background, frames)
    indirect = {}
    for spec in a.indirect:
        caller, _, glob_ = spec.partition("=")
        indirect.setdefault(caller, []).append(glob_)
    problems = []
    lib = {}
    if a.root not in frames:
        problems.append("root %s not found in any .ci file" % a.root)
        d, path = 0, []
    else:
        lib = disassembly(a.objdump, a.elf) if a.elf else {}
        d, path = worst(a.root, frames, kinds, edges, problems, indirect, lib, where)
    lines = []
    if a.elf:
        flash, ram, sec = sizes(a.size, a.elf)
        lines += ["flash_bytes=%d" % flash, "ram_bytes=%d" % ram,
                  "bss_bytes=%d" % sec.get(".bss", 0), "data_bytes=%d" % sec.get(".data", 0),
                  "stack_reserved_bytes=%d" % sec.get(".stack", 0)]
        if a.vector:
            n = check_vectors(a.objdump, a.nm, a.elf, a.vector, problems)
            lines.append("vector_table_bytes=%d" % n)
    lines += ["isr_frames_bytes=%d" % d, "isr_entry_frame_bytes=%d" % a.frame,
              "isr_stack_bytes=%d" % (d + a.frame), "isr_path=" + " > ".join(path),
              "functions=%d" % len(frames)]
    if a.background:
        bd, bpath = worst(a.background, frames, kinds, edges, problems, indirect, lib, where)
        lines += ["background_stack_bytes=%d" % bd, "background_path=" + " > ".join(bpath),
                  "stack_need_bytes=%d" % (bd + d + a.frame)]
    lines.append("problems=%d" % len(problems))
    for p in sorted(set(problems)):
        lines.append("problem: " + p)
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            f.write(text)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
