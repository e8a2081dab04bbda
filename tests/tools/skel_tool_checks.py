#!/usr/bin/python3
"""Checks the real `skel` program end to end.

Files written by `skel synth` are read back by an independent C3D reader (below, written from
the C3D format description, sharing no code with core/io), and `skel inspect --json` must agree
with that reader on every file: the generated one and, when ../shared is present, the real
recordings. Also: --help texts and one-line errors on bad input.
"""
import argparse
import json
import os
import struct
import subprocess
import sys

FAILURES = []


def check(condition, message):
    if not condition:
        FAILURES.append(message)
        print("FAIL:", message)


def read_c3d(path):
    """Minimal independent reader: Intel/MIPS processors, integer or float points."""
    data = open(path, "rb").read()
    assert data[1] == 0x50, "not a C3D file"
    pstart = (data[0] - 1) * 512
    proc = data[pstart + 3] - 83
    if proc == 2:
        raise NotImplementedError("DEC floats are not handled by this checker")
    e = ">" if proc == 3 else "<"
    groups, params = {}, {}
    pos = pstart + 4
    while True:
        nlen = struct.unpack_from("b", data, pos)[0]
        if nlen == 0:
            break
        gid = struct.unpack_from("b", data, pos + 1)[0]
        name = data[pos + 2:pos + 2 + abs(nlen)].decode("latin-1").upper()
        opos = pos + 2 + abs(nlen)
        nxt = struct.unpack_from(e + "H", data, opos)[0]
        body = opos + 2
        if gid < 0:
            groups[-gid] = name
        else:
            typ = struct.unpack_from("b", data, body)[0]
            nd = data[body + 1]
            dims = list(data[body + 2:body + 2 + nd])
            dpos = body + 2 + nd
            count = 1
            for d in dims:
                count *= d
            size = abs(typ)
            raw = data[dpos:dpos + count * size]
            if typ == -1:
                width = dims[0] if dims else 1
                value = [raw[i:i + width].decode("latin-1").rstrip(" \0")
                         for i in range(0, len(raw), width)] if width else []
            elif typ == 1:
                value = list(raw)
            elif typ == 2:
                value = list(struct.unpack(e + "%dh" % count, raw))
            else:
                value = list(struct.unpack(e + "%df" % count, raw))
            params[(gid, name)] = value
        if nxt == 0:
            break
        pos = opos + nxt
    named = {}
    for (gid, name), value in params.items():
        named[(groups.get(gid, "?"), name)] = value

    def get(g, n, default=None):
        return named.get((g, n), default)

    used = get("POINT", "USED")[0]
    scale = get("POINT", "SCALE")[0]
    rate = get("POINT", "RATE")[0]
    data_start = get("POINT", "DATA_START")[0] & 0xFFFF
    first = struct.unpack_from(e + "H", data, 6)[0]
    last = struct.unpack_from(e + "H", data, 8)[0]
    analog = struct.unpack_from(e + "H", data, 4)[0]
    start_field = get("TRIAL", "ACTUAL_START_FIELD")
    end_field = get("TRIAL", "ACTUAL_END_FIELD")
    if start_field and end_field:
        first = (start_field[0] & 0xFFFF) + (start_field[1] & 0xFFFF) * 65536
        last = (end_field[0] & 0xFFFF) + (end_field[1] & 0xFFFF) * 65536
    frames = last - first + 1
    labels = []
    n = 1
    while len(labels) < used:
        more = get("POINT", "LABELS" if n == 1 else "LABELS%d" % n)
        if more is None:
            break
        labels += [l.strip() for l in more]
        n += 1
    labels = labels[:used]
    units = (get("POINT", "UNITS") or ["mm"])[0].strip() or "mm"
    fmt, size = (e + "f", 4) if scale < 0 else (e + "h", 2)
    frame_bytes = (used * 4 + analog) * size
    off = (data_start - 1) * 512
    missing = [0] * used
    for f in range(frames):
        base = off + f * frame_bytes
        values = struct.unpack_from(e + ("%d" % (used * 4)) + fmt[1], data, base)
        for p in range(used):
            x, y, z, w = values[4 * p:4 * p + 4]
            if w < 0 or (x == 0 and y == 0 and z == 0):
                missing[p] += 1
    return {"rate": rate, "first_frame": first, "frames": frames, "labels": labels,
            "units": units, "missing": missing}


def strip(label):
    return label.rsplit(":", 1)[-1].strip()


def compare(path, skel):
    ours = read_c3d(path)
    out = subprocess.run([skel, "inspect", "--json", path], capture_output=True, text=True)
    check(out.returncode == 0, "%s: skel inspect failed: %s" % (path, out.stderr.strip()))
    if out.returncode != 0:
        return
    got = json.loads(out.stdout)
    name = os.path.basename(path)
    check(abs(got["rate"] - ours["rate"]) < 1e-6, "%s: rate %s vs %s" % (name, got["rate"], ours["rate"]))
    check(got["first_frame"] == ours["first_frame"], "%s: first frame" % name)
    check(got["frames"] == ours["frames"], "%s: frames %s vs %s" % (name, got["frames"], ours["frames"]))
    check(got["units"] == ours["units"], "%s: units" % name)
    check(got["labels_in_file"] == ours["labels"], "%s: labels differ" % name)
    check(got["missing_samples"] == sum(ours["missing"]),
          "%s: missing %s vs %s" % (name, got["missing_samples"], sum(ours["missing"])))
    per_point = [p["missing"] for p in got["points"]]
    check(per_point == ours["missing"], "%s: per-point missing counts differ" % name)
    for label, count in got["missing_by_label"].items():
        check(isinstance(count, int), "%s: missing_by_label[%s] not an int" % (name, label))
    print("ok   %-32s %6d frames %6.1f Hz %3d points %6d missing" %
          (name, got["frames"], got["rate"], len(got["labels"]), got["missing_samples"]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skel", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--shared", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)

    # --help of the program and each subcommand.
    for args in ([], ["inspect"], ["synth"]):
        out = subprocess.run([a.skel] + args + ["--help"], capture_output=True, text=True)
        check(out.returncode == 0 and len(out.stdout) > 100, "skel %s --help" % " ".join(args))

    # A recording the project makes itself, read back by the independent reader.
    demo = os.path.join(a.work, "synth.c3d")
    out = subprocess.run([a.skel, "synth", "--procedural", "walk", "--markerset",
                          os.path.join(a.config, "markersets", "phasespace-47.toml"),
                          "--out", demo, "--seconds", "4", "--seed", "3", "--gaps", "12"],
                         capture_output=True, text=True)
    check(out.returncode == 0, "skel synth: " + out.stderr.strip())
    if out.returncode == 0:
        ours = read_c3d(demo)
        check(ours["frames"] == 480 and ours["rate"] == 120.0, "synth frames/rate")
        check(ours["labels"] == [str(i) for i in range(47)], "synth labels")
        check(sum(ours["missing"]) > 0, "synth has gaps")
        compare(demo, a.skel)

    # Bad input: one line on stderr naming the file, exit status 1.
    bad = os.path.join(a.work, "not-a-c3d.c3d")
    with open(bad, "wb") as f:
        f.write(b"hello, this is not a C3D file" * 40)
    out = subprocess.run([a.skel, "inspect", bad], capture_output=True, text=True)
    check(out.returncode == 1, "bad file exit status %d" % out.returncode)
    lines = out.stderr.strip().splitlines()
    check(len(lines) == 1 and bad in lines[0] and "not a C3D file" in lines[0],
          "bad file message: %r" % out.stderr)
    out = subprocess.run([a.skel, "synth", "--procedural", "walk", "--out", demo,
                          "--markerset", bad], capture_output=True, text=True)
    check(out.returncode == 1 and len(out.stderr.strip().splitlines()) == 1,
          "bad marker set: %r" % out.stderr)

    mocap = os.path.join(a.shared, "mocap")
    if os.path.isdir(mocap):
        for name in sorted(os.listdir(mocap)):
            if name.endswith(".c3d"):
                compare(os.path.join(mocap, name), a.skel)
    else:
        print("skip: %s is absent; real recordings not checked" % mocap)

    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
