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
    first_xyz = []
    for f in range(frames):
        base = off + f * frame_bytes
        values = struct.unpack_from(e + ("%d" % (used * 4)) + fmt[1], data, base)
        for p in range(used):
            x, y, z, w = values[4 * p:4 * p + 4]
            if w < 0 or (x == 0 and y == 0 and z == 0):
                missing[p] += 1
            if f == 0:
                s = 1.0 if scale < 0 else scale
                first_xyz.append(None if w < 0 else (x * s, y * s, z * s))
    return {"rate": rate, "first_frame": first, "frames": frames, "labels": labels,
            "units": units, "missing": missing, "first_xyz": first_xyz}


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


JOINTS = ["neck", "root", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow",
          "l_wrist", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle"]


def write_bvh(path, frames=121):
    """A small BVH with the CMU MotionBuilder joint names (so that its family is detected), in
    CMU units (Y up), frame 0 a synthetic T-pose, then a slow knee bend and arm swing."""
    # name, parent, offset, channels (root: 6, others: 3 rotations, ZYX)
    joints = [
        ("Hips", None, (0, 0, 0)), ("Spine", "Hips", (0, 2, 0)), ("Spine1", "Spine", (0, 2, 0)),
        ("Neck1", "Spine1", (0, 1.8, 0)), ("Head", "Neck1", (0, 1.8, 0)),
        ("LeftArm", "Spine1", (3.4, 1.2, 0)), ("LeftForeArm", "LeftArm", (5.2, 0, 0)),
        ("LeftHand", "LeftForeArm", (3.6, 0, 0)), ("LeftHandIndex1", "LeftHand", (0.6, 0, 0)),
        ("RightArm", "Spine1", (-3.4, 1.2, 0)), ("RightForeArm", "RightArm", (-5.2, 0, 0)),
        ("RightHand", "RightForeArm", (-3.6, 0, 0)), ("RightHandIndex1", "RightHand", (-0.6, 0, 0)),
        ("LeftUpLeg", "Hips", (1.6, -1.9, 0.5)), ("LeftLeg", "LeftUpLeg", (0, -7.6, 0)),
        ("LeftFoot", "LeftLeg", (0, -8.1, 0)), ("LeftToeBase", "LeftFoot", (0, -0.5, 2.3)),
        ("RightUpLeg", "Hips", (-1.6, -1.9, 0.5)), ("RightLeg", "RightUpLeg", (0, -7.4, 0)),
        ("RightFoot", "RightLeg", (0, -8.2, 0)), ("RightToeBase", "RightFoot", (0, -0.5, 2.3)),
    ]
    lines = ["HIERARCHY"]

    def emit(name, depth):
        parent, offset = [(p, o) for n, p, o in joints if n == name][0][0:2]
        pad = "\t" * depth
        lines.append(pad + ("ROOT " if parent is None else "JOINT ") + name)
        lines.append(pad + "{")
        lines.append(pad + "\tOFFSET %g %g %g" % offset)
        lines.append(pad + "\tCHANNELS " + ("6 Xposition Yposition Zposition " if parent is None
                                             else "3 ") + "Zrotation Yrotation Xrotation")
        children = [n for n, p, o in joints if p == name]
        for c in children:
            emit(c, depth + 1)
        if not children:
            lines.append(pad + "\tEnd Site")
            lines.append(pad + "\t{")
            lines.append(pad + "\t\tOFFSET 0 1 0")
            lines.append(pad + "\t}")
        lines.append(pad + "}")

    emit("Hips", 0)
    lines += ["MOTION", "Frames: %d" % frames, "Frame Time: .0083333"]
    order = []

    def collect(name):
        order.append(name)
        for n, p, o in joints:
            if p == name:
                collect(n)

    collect("Hips")
    for f in range(frames):
        t = max(f, 1) / 120.0
        values = [0.5 * t, 16.5 - 0.5 * t, 2.0 + 10 * t]
        for name in order:
            rot = [0.0, 0.0, 0.0]
            if f > 0:
                if name in ("LeftLeg", "RightLeg"):
                    rot = [0.0, 0.0, 40.0 * t]
                elif name in ("LeftUpLeg", "RightUpLeg"):
                    rot = [0.0, 0.0, -20.0 * t]
                elif name in ("LeftArm", "RightArm"):
                    rot = [10.0 * t, 5.0, 30.0 * t]
                else:
                    rot = [3.0 * t, 2.0 * t, 1.5]
            values += rot
        lines.append(" ".join("%.4f" % v for v in values))
    with open(path, "w", newline="") as f:
        f.write("\r\n".join(lines) + "\r\n")


def read_csv(path):
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    return rows[0], rows[1:]


def check_bvh_synth(skel, config, work):
    """skel synth IN.bvh: the C3D, the truth CSVs, the summary line and bad input."""
    markerset = os.path.join(config, "markersets", "phasespace-47.toml")
    bvh = os.path.join(work, "small.bvh")
    write_bvh(bvh)
    c3d = os.path.join(work, "bvh.c3d")
    joints_csv = os.path.join(work, "bvh.joints.csv")
    markers_csv = os.path.join(work, "bvh.markers.csv")
    out = subprocess.run([skel, "synth", bvh, "--markerset", markerset, "--out", c3d,
                          "--truth-joints", joints_csv, "--truth-markers", markers_csv,
                          "--noise-mm", "0", "--skin-mm", "0"], capture_output=True, text=True)
    check(out.returncode == 0, "skel synth BVH: " + out.stderr.strip())
    if out.returncode != 0:
        return
    summary = out.stdout.strip().splitlines()
    check(len(summary) == 1 and "family cmu-mb-2010" in summary[0] and
          "skipped 1 (synthetic T-pose)" in summary[0] and "120 frames at 120 Hz" in summary[0],
          "synth BVH summary: %r" % out.stdout)
    ours = read_c3d(c3d)
    check(ours["frames"] == 120 and ours["rate"] == 120.0, "synth BVH frames/rate %s %s" %
          (ours["frames"], ours["rate"]))
    check(ours["labels"] == [str(i) for i in range(47)], "synth BVH labels")
    check(sum(ours["missing"]) == 0, "synth BVH: no gaps without --occlude")
    compare(c3d, skel)

    header, rows = read_csv(joints_csv)
    expected = ["frame", "time_s"] + ["%s_%s" % (j, a) for j in JOINTS
                                      for a in ("x", "y", "z", "state")]
    check(header == expected, "truth joints header: %r" % header[:6])
    check(len(rows) == 120, "truth joints rows: %d" % len(rows))
    if rows:
        check(rows[0][0] == "1" and rows[0][1] == "0.000000" and rows[1][1] == "0.008333",
              "truth joints frame/time columns: %r" % rows[0][:2])
        check(all(len(r) == len(expected) for r in rows), "truth joints column counts")
        check(all(r[5 + 4 * j] == "visible" for r in rows for j in range(14)), "truth joints states")
        # Z up, mm: the hips near 0.9 m, the ankles below the knees, the neck above the root.
        first = [float(v) for i, v in enumerate(rows[0]) if i >= 2 and (i - 2) % 4 != 3]
        z = dict((JOINTS[j], first[3 * j + 2]) for j in range(14))
        check(700 < z["l_hip"] < 1000 and z["l_ankle"] < z["l_knee"] < z["l_hip"] and
              z["neck"] > z["root"], "truth joints heights: %r" % z)
    header, rows = read_csv(markers_csv)
    check(header[:6] == ["frame", "time_s", "0_x", "0_y", "0_z", "0_state"] and len(rows) == 120,
          "truth markers header/rows")
    if rows and len(ours["first_xyz"]) == 47:
        worst = 0.0
        for p in range(47):
            truth = [float(v) for v in rows[0][2 + 4 * p:5 + 4 * p]]
            worst = max(worst, max(abs(a - b) for a, b in zip(truth, ours["first_xyz"][p])))
        check(worst < 0.002, "noise-free C3D vs truth markers: %g mm" % worst)

    # Resampled, occluded, noisy; and a mapping file.
    occ = os.path.join(work, "bvh_occ.c3d")
    mapping = os.path.join(work, "mapping.toml")
    with open(mapping, "w") as f:
        f.write('name = "mine"\nbase = "cmu-mb-2010"\n[joints]\nneck = "Head"\n')
    out = subprocess.run([skel, "synth", bvh, "--markerset", markerset, "--out", occ,
                          "--truth-joints", joints_csv, "--fps", "60", "--lead-in-s", "0.2",
                          "--occlude", "segment:0.1-0.3:40%", "--seed", "4", "--mapping", mapping],
                         capture_output=True, text=True)
    check(out.returncode == 0 and "family mine" in out.stdout, "skel synth --occlude: " +
          out.stderr.strip() + out.stdout.strip())
    if out.returncode == 0:
        ours = read_c3d(occ)
        check(ours["frames"] == 60 and ours["rate"] == 60.0, "synth --fps 60 frames/rate")
        check(sum(ours["missing"]) > 0, "synth --occlude has gaps")
        compare(occ, skel)
        check(len(read_csv(joints_csv)[1]) == 60, "truth joints rows at 60 Hz")

    # Bad input: one line, exit status 1.
    bad = os.path.join(work, "bad.bvh")
    with open(bvh, newline="") as f:
        text = f.read()
    with open(bad, "w", newline="") as f:
        f.write(text[:text.rfind("\r\n", 0, len(text) * 2 // 3) + 2])  # motion cut short
    for args, what in (([bad, "--truth-joints", joints_csv], "truncated BVH"),
                       ([bvh], "missing --truth-joints"),
                       ([bvh, "--procedural", "walk"], "both inputs"),
                       ([bvh, "--truth-joints", joints_csv, "--occlude", "pair:1:200%"],
                        "bad --occlude"),
                       ([bvh, "--truth-joints", joints_csv, "--gaps", "3"], "--gaps with a BVH")):
        out = subprocess.run([skel, "synth"] + args + ["--markerset", markerset, "--out",
                                                        os.path.join(work, "never.c3d")],
                             capture_output=True, text=True)
        lines = out.stderr.strip().splitlines()
        check(out.returncode == 1 and len(lines) == 1, "%s: exit %d, %r" %
              (what, out.returncode, out.stderr))
        if what == "truncated BVH" and lines:
            check(lines[0].startswith("skel: " + bad + ":") and "motion ends after" in lines[0],
                  "truncated BVH message: %r" % lines[0])
    print("ok   skel synth IN.bvh (C3D, truth joints and markers, --fps, --occlude, --mapping, "
          "bad input)")


JOINT_STATES = {"uninitialised", "estimated", "visible", "corrected"}
SEGMENT_STATES = {"waiting", "tracked", "predicted", "unposed"}


def check_solve_and_joints(skel, config, work):
    """skel solve --joints-out/--segments-out on a BVH-driven recording, checked here from the
    CSVs alone; then skel joints, whose error and bone figures are recomputed here."""
    markerset = os.path.join(config, "markersets", "phasespace-47.toml")
    bvh = os.path.join(work, "long.bvh")
    write_bvh(bvh, frames=1201)
    c3d = os.path.join(work, "long.c3d")
    truth_csv = os.path.join(work, "long.truth.csv")
    out = subprocess.run([skel, "synth", bvh, "--markerset", markerset, "--out", c3d,
                          "--truth-joints", truth_csv, "--noise-mm", "0.5", "--skin-mm", "1"],
                         capture_output=True, text=True)
    check(out.returncode == 0, "skel synth long BVH: " + out.stderr.strip())
    if out.returncode != 0:
        return
    joints_csv = os.path.join(work, "long.joints.csv")
    segments_csv = os.path.join(work, "long.segments.csv")
    out = subprocess.run([skel, "solve", c3d, "--markerset", markerset, "--joints-out", joints_csv,
                          "--segments-out", segments_csv], capture_output=True, text=True)
    check(out.returncode == 0, "skel solve --joints-out: " + out.stderr.strip())
    if out.returncode != 0:
        return
    check("joints initialised at (s):" in out.stdout, "solve prints when joints initialised")
    header, rows = read_csv(joints_csv)
    names = [header[i][:-2] for i in range(2, len(header), 4)]
    check(len(names) == 14 and names[0] == "neck" and names[13] == "l_ankle",
          "joints CSV names %r" % names[:3])
    check(len(rows) == 1200, "joints CSV rows %d" % len(rows))
    initialised = 0
    for row in rows:
        check(len(row) == len(header), "joints CSV row width")
        for k in range(len(names)):
            x, y, z, state = row[2 + 4 * k: 6 + 4 * k]
            check(state in JOINT_STATES, "joint state %r" % state)
            check((x == "") == (state == "uninitialised"), "empty cells iff uninitialised")
            initialised += state != "uninitialised"
    check(initialised > 0, "some joint initialises on the long BVH")
    header, rows = read_csv(segments_csv)
    check(len(header) == 2 + 15 * 10 and header[2:12] == [
        "head_" + f for f in ("x", "y", "z", "qw", "qx", "qy", "qz", "state", "measured",
                              "residual_mm")], "segments CSV header %r" % header[2:5])
    for row in rows[-10:]:
        for k in range(15):
            cells = row[2 + 10 * k: 12 + 10 * k]
            check(cells[7] in SEGMENT_STATES, "segment state %r" % cells[7])
            if cells[0]:
                q = [float(v) for v in cells[3:7]]
                check(abs(sum(v * v for v in q) - 1.0) < 1e-5 and q[0] >= 0.0,
                      "segment quaternion %r" % q)

    # skel joints against the truth, recomputed here.
    stats_json = os.path.join(work, "long.joints.json")
    out = subprocess.run([skel, "joints", joints_csv, "--truth", truth_csv, "--after", "2",
                          "--json", stats_json], capture_output=True, text=True)
    check(out.returncode == 0, "skel joints: " + out.stderr.strip())
    if out.returncode != 0:
        return
    with open(stats_json) as f:
        stats = json.load(f)
    _, solved = read_csv(joints_csv)
    _, truth = read_csv(truth_csv)
    t0 = float(truth[0][1])
    for k, name in enumerate(names):
        sum2, n = 0.0, 0
        for s_row, t_row in zip(solved, truth):
            if float(t_row[1]) - t0 < 2.0 - 1e-9 or s_row[2 + 4 * k] == "":
                continue
            d = [float(s_row[2 + 4 * k + a]) - float(t_row[2 + 4 * k + a]) for a in range(3)]
            sum2 += sum(v * v for v in d)
            n += 1
        row = stats["joints"][k]
        check(row["joint"] == name and row["compared"][0] == n, "skel joints %s count" % name)
        if n > 0:
            mine = (sum2 / n) ** 0.5
            check(abs(row["rmse_mm"][0] - mine) < 1e-3 + 1e-3 * mine,
                  "skel joints %s RMSE %s vs %s" % (name, row["rmse_mm"][0], mine))
    # One bone: mean length over the frames with both joints, from 2 s after the first.
    bone = [b for b in stats["bones"] if b["from"] == "r_hip" and b["to"] == "r_knee"][0]
    a, b = names.index("r_hip"), names.index("r_knee")
    lengths, first = [], None
    for s_row in solved:
        if s_row[2 + 4 * a] == "" or s_row[2 + 4 * b] == "":
            continue
        t = float(s_row[1])
        first = t if first is None else first
        if t + 1e-9 < first + 2.0:
            continue
        lengths.append(sum((float(s_row[2 + 4 * a + i]) - float(s_row[2 + 4 * b + i])) ** 2
                           for i in range(3)) ** 0.5)
    check(bone["frames"] == len(lengths), "bone frames %s vs %d" % (bone["frames"], len(lengths)))
    if lengths:
        check(abs(bone["mean_mm"] - sum(lengths) / len(lengths)) < 1e-2, "bone mean")

    # A malformed joints CSV: exit 1, one line naming the file.
    bad = os.path.join(work, "bad.joints.csv")
    with open(bad, "w") as f:
        f.write("frame,time_s,neck_x,neck_y,neck_z,neck_state\n1,0.0,1,2,3,flying\n")
    out = subprocess.run([skel, "joints", bad], capture_output=True, text=True)
    lines = out.stderr.strip().splitlines()
    check(out.returncode == 1 and len(lines) == 1 and bad in lines[0],
          "bad joints CSV: %r" % out.stderr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skel", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--shared", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)

    # --help of the program and each subcommand.
    for args in ([], ["inspect"], ["synth"], ["solve"], ["eval"], ["joints"]):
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

    check_bvh_synth(a.skel, a.config, a.work)
    check_solve_and_joints(a.skel, a.config, a.work)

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
