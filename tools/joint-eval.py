#!/usr/bin/python3
"""Joint-centre accuracy on synthetic recordings driven by real motion (BVH), end to end with
the real `skel` program: `skel synth` (truth), `skel solve --joints-out`, `skel joints --truth`.

For every BVH file given (default: all of ../shared/data/bvh), it makes a clean recording and one
with whole segments occluded over a fraction of the frames, solves both, and prints per joint the
RMSE after 2 s and after 10 s of motion, the occluded/clean ratio, and whether any joint was lost.

  /usr/bin/python3 tools/joint-eval.py [--skel build/release/tools/skel] [--out /tmp/joint-eval]
      [--noise-mm 1] [--skin-mm 3] [--occlude segment:0.5-2:30%] [--seed 1] [BVH ...]
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s%s" % (" ".join(cmd), p.stdout, p.stderr))
    return p.stdout


def fmt(v):
    if v is None or (isinstance(v, float) and (math.isnan(v) or math.isinf(v))):
        return "n/a"
    return "%.1f" % v


def solve(args, bvh, tag, occlude):
    base = os.path.join(args.out, os.path.splitext(os.path.basename(bvh))[0] + tag)
    cmd = [args.skel, "synth", bvh, "--markerset", args.markerset, "--out", base + ".c3d",
           "--truth-joints", base + ".truth.csv", "--noise-mm", str(args.noise_mm),
           "--skin-mm", str(args.skin_mm), "--seed", str(args.seed)]
    if occlude:
        cmd += ["--occlude", occlude]
    synth = run(cmd).strip()
    run([args.skel, "solve", base + ".c3d", "--markerset", args.markerset,
         "--joints-out", base + ".joints.csv"])
    run([args.skel, "joints", base + ".joints.csv", "--truth", base + ".truth.csv",
         "--after", "2", "--after", "10", "--json", base + ".json"])
    with open(base + ".json") as f:
        stats = json.load(f)
    # Lost: frames in which a joint is uninitialised after it had been initialised.
    with open(base + ".joints.csv") as f:
        rows = [line.rstrip("\n").split(",") for line in f][1:]
    lost = {}
    for k, j in enumerate(stats["joints"]):
        seen, n = False, 0
        for row in rows:
            up = row[2 + 4 * k] != ""
            seen = seen or up
            n += seen and not up
        lost[j["joint"]] = n
    stats["lost_frames"] = lost
    return synth, stats


def nan_to_none(v):
    return None if v is None or math.isnan(v) or math.isinf(v) else v


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skel", default=os.path.join(ROOT, "build/release/tools/skel"))
    ap.add_argument("--markerset", default=os.path.join(ROOT, "config/markersets/phasespace-47.toml"))
    ap.add_argument("--out", default="/tmp/joint-eval")
    ap.add_argument("--noise-mm", type=float, default=1.0)
    ap.add_argument("--skin-mm", type=float, default=3.0)
    ap.add_argument("--occlude", default="segment:0.5-2:30%",
                    help="occlusion of the second run (skel synth --occlude)")
    ap.add_argument("--per-segment", type=float, default=None,
                    help="instead: hide each segment this fraction of the time on average, in "
                         "0.5-2 s gaps (segment:0.5-2:N with N from the take's length)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write every figure as JSON here")
    ap.add_argument("bvh", nargs="*")
    args = ap.parse_args()
    files = args.bvh or sorted(glob.glob(os.path.join(ROOT, "..", "shared", "data", "bvh", "*.bvh")))
    if not files:
        sys.exit("no BVH files (../shared/data/bvh is absent); name some")
    os.makedirs(args.out, exist_ok=True)
    summary = []
    for bvh in files:
        name = os.path.splitext(os.path.basename(bvh))[0]
        clean_line, clean = solve(args, bvh, "", None)
        occlude = args.occlude
        if args.per_segment is not None:
            words = clean_line.split()
            frames, rate = int(words[2]), float(words[5])
            count = round(15 * args.per_segment * (frames / rate) / 1.25)
            occlude = "segment:0.5-2:%d" % count
        occ_line, occ = solve(args, bvh, ".occluded", occlude)
        print("## %s\n" % name)
        print("- clean: " + clean_line)
        print("- occluded: " + occ_line + "\n")
        print("| joint | after 2 s | after 10 s | occluded, after 2 s | occluded, after 10 s | "
              "ratio (2 s) | ratio (10 s) | occluded: frames uninitialised after 2 s |")
        print("|---|---|---|---|---|---|---|---|")
        rows = []
        for c, o in zip(clean["joints"], occ["joints"]):
            c2, c10 = (nan_to_none(v) for v in c["rmse_mm"])
            o2, o10 = (nan_to_none(v) for v in o["rmse_mm"])
            r2 = o2 / c2 if c2 and o2 is not None else None
            r10 = o10 / c10 if c10 and o10 is not None else None
            rows.append({"joint": c["joint"], "clean_2s": c2, "clean_10s": c10, "occluded_2s": o2,
                         "occluded_10s": o10, "ratio_2s": r2, "ratio_10s": r10,
                         "clean_uninitialised_2s": c["uninitialised"][0],
                         "occluded_uninitialised_2s": o["uninitialised"][0]})
            print("| %s | %s | %s | %s | %s | %s | %s | %d |" % (
                c["joint"], fmt(c2), fmt(c10), fmt(o2), fmt(o10), fmt(r2), fmt(r10),
                o["uninitialised"][0]))
        med = [nan_to_none(v) for v in clean["median_rmse_mm"]]
        worst = [nan_to_none(v) for v in clean["worst_rmse_mm"]]
        omed = [nan_to_none(v) for v in occ["median_rmse_mm"]]
        print("| **median** | %s | %s | %s | %s | | | |" % (fmt(med[0]), fmt(med[1]), fmt(omed[0]), fmt(omed[1])))
        print("| **worst** | %s | %s | | | | | |\n" % (fmt(worst[0]), fmt(worst[1])))
        summary.append({"file": name, "clean_median": med, "clean_worst": worst,
                        "occluded_median": omed, "joints": rows,
                        "lost_frames": sum(occ["lost_frames"].values()),
                        "clean_lost_frames": sum(clean["lost_frames"].values())})
    print("## Summary\n")
    print("| file | median after 2 s | median after 10 s | worst after 2 s | worst after 10 s | "
          "occluded median after 2 s / 10 s | max ratio occluded/clean | initialised later when occluded | "
          "frames lost (occluded) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for s in summary:
        ratios = [r[k] for r in s["joints"] for k in ("ratio_2s", "ratio_10s") if r[k] is not None]
        later = [r["joint"] for r in s["joints"]
                 if r["occluded_uninitialised_2s"] > r["clean_uninitialised_2s"]]
        print("| %s | %s | %s | %s | %s | %s / %s | %s | %s | %d |" % (
            s["file"], fmt(s["clean_median"][0]), fmt(s["clean_median"][1]),
            fmt(s["clean_worst"][0]), fmt(s["clean_worst"][1]), fmt(s["occluded_median"][0]),
            fmt(s["occluded_median"][1]), fmt(max(ratios) if ratios else None),
            ", ".join(later) or "none", s["lost_frames"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=1)


if __name__ == "__main__":
    main()
