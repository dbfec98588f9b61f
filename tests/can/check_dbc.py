#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The DBC against a reader this project did not write (Debian's canmatrix).

    check_dbc.py GENERATOR DBC

Loads DBC with canmatrix, strictly: any message canmatrix logs or prints while loading fails,
and what it read is counted against the file's own BO_/SG_/SIG_VALTYPE_/VAL_ lines, so a line
it skipped does not pass unnoticed. Then runs GENERATOR (tests/can/dbc_frames: frames encoded
by the drive's codec, with the values given to it, JSON lines) and checks, both ways:
  - every codec message is a DBC frame with its ID (node 1), name, length 8 and sender, and
    every DBC frame is a codec message;
  - each frame decodes through canmatrix (frame.decode, multiplex-aware) to exactly the
    codec's signals (for SET_PARAM/PARAM_VALUE: type plus value_f32 when type = 0, value_i32
    when type = 1), each to its value: integers exactly, f32 to the same IEEE-754 value
    (1 ulp of float32 allowed), scaled integers within half a scale step;
  - canmatrix re-encodes the decoded raw values to the codec's bytes (no bit the codec sets
    is left undescribed or described twice);
  - each signal's start bit and length, as canmatrix reads them, cover exactly the bits the
    codec writes for that field (the generator's "span" lines), whatever the test values;
  - every DBC signal (each multiplexed one too) was exercised by some frame.
Exit status 0 when all hold, 1 with every failure listed otherwise, 2 on usage.
"""
import contextlib
import io
import json
import logging
import math
import re
import struct
import subprocess
import sys

# At import canmatrix warns about formats whose optional modules are missing (xls, arxml...):
# not about DBC, so those go nowhere; the load below listens to it again.
logging.getLogger("canmatrix").addHandler(logging.NullHandler())
try:
    import canmatrix
    import canmatrix.formats
except ImportError as e:  # pragma: no cover - the configure step checks this
    print("check_dbc: canmatrix is not importable (%s); apt-get install python3-canmatrix" % e)
    sys.exit(2)

NODE = 1
CMD_BITS = 5

failures = []


def fail(msg):
    failures.append(msg)


class Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.DEBUG)
        self.records = []

    def emit(self, record):
        self.records.append(record)


def canmatrix_version():
    v = getattr(canmatrix, "__version__", "?")
    try:
        deb = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-canmatrix"],
                             capture_output=True, text=True, timeout=10)
        if deb.returncode == 0 and deb.stdout:
            v += " (python3-canmatrix %s)" % deb.stdout
    except (OSError, subprocess.SubprocessError):
        pass
    return v


def load_strict(path):
    """canmatrix's DBC loader logs errors and prints "error with line no" for lines it
    cannot parse and goes on; both are failures here."""
    handler = Collect()
    root = logging.getLogger("canmatrix")
    root.addHandler(handler)
    old_level = root.level
    root.setLevel(logging.INFO)
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            db = canmatrix.formats.loadp_flat(path)
    finally:
        root.removeHandler(handler)
        root.setLevel(old_level)
    for r in handler.records:
        fail("canmatrix %s while loading: %s" % (r.levelname, r.getMessage()))
    if out.getvalue().strip():
        fail("canmatrix printed while loading: %s" % out.getvalue().strip())
    if db is None:
        print("FAIL canmatrix did not load %s" % path)
        sys.exit(1)
    return db


def count_lines(path):
    """What the file says, by keyword (not a parser: counts only)."""
    n = {"BO_": 0, "SG_": 0, "SIG_VALTYPE_": 0, "VAL_": 0}
    vals = []
    with open(path, encoding="iso-8859-1") as f:
        for line in f:
            s = line.strip()
            for k in n:
                if s.startswith(k + " "):
                    n[k] += 1
            m = re.match(r"VAL_\s+(\d+)\s+(\w+)\s", s)
            if m:
                vals.append((int(m.group(1)), m.group(2)))
    return n, vals


def check_structure(db, path):
    n, vals = count_lines(path)
    frames = list(db.frames)
    sigs = [s for f in frames for s in f.signals]
    if len(frames) != n["BO_"]:
        fail("canmatrix read %d frames, the file has %d BO_ lines" % (len(frames), n["BO_"]))
    if len(sigs) != n["SG_"]:
        fail("canmatrix read %d signals, the file has %d SG_ lines" % (len(sigs), n["SG_"]))
    floats = sum(1 for s in sigs if s.is_float)
    if floats != n["SIG_VALTYPE_"]:
        fail("canmatrix has %d float signals, the file has %d SIG_VALTYPE_ lines" % (floats, n["SIG_VALTYPE_"]))
    for fid, sname in vals:
        f = db.frame_by_id(canmatrix.ArbitrationId(fid))
        s = f.signal_by_name(sname) if f is not None else None
        if s is None or not s.values:
            fail("VAL_ %d %s: canmatrix attached no value table" % (fid, sname))
    for f in frames:
        where = f.name
        if f.arbitration_id.extended or f.is_fd or f.is_j1939:
            fail("%s: not a classic 11-bit CAN frame" % where)
        if f.size != 8:
            fail("%s: %d bytes, the codec sends 8" % (where, f.size))
        if len(f.transmitters) != 1 or f.transmitters[0] not in ("HOST", "SERVO"):
            fail("%s: transmitters %s" % (where, f.transmitters))
        if f.is_complex_multiplexed or f.is_pdu_container:
            fail("%s: extended multiplexing or a container, which the codec does not use" % where)
        muxers = [s for s in f.signals if s.is_multiplexer]
        if len(muxers) > 1:
            fail("%s: %d multiplexors" % (where, len(muxers)))
        if f.is_multiplexed != bool(muxers):
            fail("%s: multiplexed %s with %d multiplexors" % (where, f.is_multiplexed, len(muxers)))
        for s in f.signals:
            w = "%s.%s" % (where, s.name)
            if not s.is_little_endian:
                fail("%s: big-endian; the codec packs little-endian fields" % w)
            if s.start_bit < 0 or s.start_bit + s.size > 8 * f.size:
                fail("%s: bits %d..%d outside the frame" % (w, s.start_bit, s.start_bit + s.size - 1))
            if s.is_float and s.size != 32:
                fail("%s: float of %d bits; the codec sends f32" % (w, s.size))
            if s.mux_val is not None:
                if not muxers:
                    fail("%s: m%s without a multiplexor" % (w, s.mux_val))
                elif not (muxers[0].min <= s.mux_val <= muxers[0].max):
                    fail("%s: m%s outside the multiplexor's range [%s|%s]" % (w, s.mux_val, muxers[0].min, muxers[0].max))
        # No two signals that can apply together overlap.
        groups = {None}
        groups.update(s.mux_val for s in f.signals if s.mux_val is not None)
        for g in groups:
            live = [s for s in f.signals if s.mux_val is None or s.mux_val == g]
            spans = sorted((s.start_bit, s.start_bit + s.size, s.name) for s in live)
            for a, b in zip(spans, spans[1:]):
                if a[1] > b[0]:
                    fail("%s: %s and %s overlap (mux group %s)" % (where, a[2], b[2], g))


def run_generator(exe):
    p = subprocess.run([exe], capture_output=True, text=True, timeout=30)
    if p.returncode != 0:
        print("FAIL %s exited %d: %s" % (exe, p.returncode, p.stderr.strip()))
        sys.exit(1)
    msgs, frames, spans = [], [], []
    kinds = {"message": msgs, "frame": frames, "span": spans}
    for i, line in enumerate(p.stdout.splitlines(), 1):
        try:
            o = json.loads(line)
        except ValueError as e:
            print("FAIL %s line %d is not JSON (%s): %s" % (exe, i, e, line))
            sys.exit(1)
        if o.get("kind") not in kinds:
            print("FAIL %s line %d: unknown kind: %s" % (exe, i, line))
            sys.exit(1)
        kinds[o["kind"]].append(o)
    return msgs, frames, spans


def bits_text(mask):
    b = [i for i in range(64) if mask >> i & 1]
    return "bits %d..%d" % (b[0], b[-1]) if b and b[-1] - b[0] + 1 == len(b) else "bits %s" % b


def check_spans(db, spans):
    seen = set()
    for sp in spans:
        f = db.frame_by_id(canmatrix.ArbitrationId(sp["id"]))
        where = "%s.%s" % (sp["name"], sp["signal"])
        if f is None:
            fail("%s: ID 0x%03X not in the DBC" % (where, sp["id"]))
            continue
        s = f.signal_by_name(sp["signal"])
        if s is None:
            fail("%s: the codec writes this field, the DBC has no such signal" % where)
            continue
        seen.add((f.name, s.name))
        codec = int.from_bytes(bytes.fromhex(sp["mask"]), "little")
        dbc = ((1 << s.size) - 1) << s.start_bit
        if codec != dbc:
            fail("%s: the DBC says %s (start %d, length %d), the codec writes %s"
                 % (where, bits_text(dbc), s.start_bit, s.size, bits_text(codec)))
    for f in db.frames:
        for s in f.signals:
            if (f.name, s.name) not in seen:
                fail("%s.%s: the generator gave no span of this signal" % (f.name, s.name))


def check_messages(db, msgs, frames):
    by_id = {f.arbitration_id.id: f for f in db.frames}
    ids = set()
    for m in msgs:
        fid = (NODE << CMD_BITS) | m["cmd"]
        ids.add(fid)
        f = by_id.get(fid)
        if f is None:
            fail("codec message %s (0x%03X) is not in the DBC" % (m["name"], fid))
            continue
        if f.name != m["name"]:
            fail("0x%03X: DBC name %s, codec name %s" % (fid, f.name, m["name"]))
        sender = "SERVO" if m["dir"] == "to_host" else "HOST"
        if f.transmitters != [sender]:
            fail("%s: DBC sender %s, the codec's direction says %s" % (m["name"], f.transmitters, sender))
        if not any(fr["id"] == fid for fr in frames):
            fail("%s: the generator sent no frame of it" % m["name"])
    for fid, f in by_id.items():
        if fid not in ids:
            fail("DBC frame %s (0x%03X) is not a codec message" % (f.name, fid))


def f32_ordered(bits):
    """float32 bits as integers in the order of their values (for ulp distances)."""
    return bits if bits < 0x80000000 else 0x80000000 - bits


def f32_bits_of(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


def check_value(where, dec, exp):
    phys = dec.phys_value
    if "int" in exp:
        if dec.signal.is_float or phys != exp["int"]:
            fail("%s: decoded %s, the codec encoded %d" % (where, phys, exp["int"]))
    elif "f32" in exp:
        want = int(exp["f32"], 16)
        try:
            got = f32_bits_of(float(phys))
        except (OverflowError, ValueError, TypeError) as e:
            fail("%s: decoded %s, not a float32 (%s)" % (where, phys, e))
            return
        wantf = struct.unpack("<f", struct.pack("<I", want))[0]
        if not dec.signal.is_float:
            fail("%s: the DBC does not declare it IEEE float (SIG_VALTYPE_)" % where)
        elif abs(f32_ordered(got) - f32_ordered(want)) > 1:
            fail("%s: decoded %r, the codec encoded %r (0x%08x)" % (where, float(phys), wantf, want))
    elif "scaled" in exp:
        x, step = exp["scaled"], exp["step"]
        got = float(phys)
        if not math.isfinite(got) or abs(got - x) > 0.5 * step * (1 + 1e-9):
            fail("%s: decoded %r, the codec encoded %r (scale step %g: within %g expected)" % (where, got, x, step, step / 2))
    else:
        fail("%s: unknown expectation %s" % (where, exp))


def check_frames(db, frames):
    used = set()
    for fr in frames:
        f = db.frame_by_id(canmatrix.ArbitrationId(fr["id"]))
        tag = "%s [%s]" % (fr["name"], fr["data"])
        if f is None:
            fail("%s: ID 0x%03X not in the DBC" % (tag, fr["id"]))
            continue
        data = bytes.fromhex(fr["data"])
        if len(data) != fr["dlc"] or len(data) != f.size:
            fail("%s: %d bytes, DBC %d" % (tag, len(data), f.size))
            continue
        try:
            dec = f.decode(data)
        except Exception as e:  # canmatrix raises its own types
            fail("%s: canmatrix cannot decode it: %r" % (tag, e))
            continue
        exp = fr["signals"]
        if set(dec) != set(exp):
            missing = sorted(set(exp) - set(dec))
            extra = sorted(set(dec) - set(exp))
            fail("%s: DBC signals differ from the codec's: missing %s, not in the codec %s" % (tag, missing, extra))
        for name in sorted(set(dec) & set(exp)):
            check_value("%s.%s" % (tag, name), dec[name], exp[name])
            used.add((f.name, name))
        # Back: canmatrix packs the decoded raw values into the codec's bytes.
        try:
            again = bytes(f.encode({n: d.raw_value for n, d in dec.items()}))
        except Exception as e:
            fail("%s: canmatrix cannot encode it back: %r" % (tag, e))
            continue
        if again != data:
            fail("%s: canmatrix re-encodes the decoded values as %s" % (tag, again.hex()))
    for f in db.frames:
        for s in f.signals:
            if (f.name, s.name) not in used:
                fail("%s.%s: no frame of the codec exercised this DBC signal" % (f.name, s.name))


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip())
        return 2
    exe, path = argv[1], argv[2]
    print("canmatrix %s" % canmatrix_version())
    db = load_strict(path)
    check_structure(db, path)
    msgs, frames, spans = run_generator(exe)
    if not msgs or not frames:
        fail("the generator printed %d messages and %d frames" % (len(msgs), len(frames)))
    check_messages(db, msgs, frames)
    check_frames(db, frames)
    check_spans(db, spans)
    nsig = sum(len(fr["signals"]) for fr in frames)
    if failures:
        for m in failures:
            print("FAIL " + m)
        print("%d failure(s); %s against %d frames (%d signals) of the codec" % (len(failures), path, len(frames), nsig))
        return 1
    print("ok: %d frames (%d signals, %d messages) of the codec decode through %s with canmatrix; %d field spans match"
          % (len(frames), nsig, len(msgs), path, len(spans)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
