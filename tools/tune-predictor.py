#!/usr/bin/python3
"""Grid search of the marker predictor's options on real recordings, with `skel eval`.

  tools/tune-predictor.py --skel build/release/tools/skel --markerset config/markersets/cmu-41.toml \
      --files ../shared/data/mocap/85_12.c3d ../shared/data/mocap/HDM_mm_01-02_03_120.c3d \
      --grid filter.acceleration_psd=1e6,1e7,1e8 --grid partial_rigid_sigma_mm=8,15,30

Prints, for every combination, the overall RMSE and the RMSE per occlusion kind on each file
(the UKF only; the seed and gap spec are skel eval's defaults unless given), best last.
"""
import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skel", required=True)
    ap.add_argument("--markerset", required=True)
    ap.add_argument("--files", nargs="+", required=True)
    ap.add_argument("--grid", action="append", default=[], help="NAME=V1,V2,...")
    ap.add_argument("--set", action="append", default=[], help="fixed NAME=VALUE")
    ap.add_argument("--seed", default="1")
    a = ap.parse_args()
    axes = []
    for g in a.grid:
        name, values = g.split("=", 1)
        axes.append([(name, v) for v in values.split(",")])
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for combo in itertools.product(*axes) if axes else [()]:
            settings = list(a.set) + ["%s=%s" % kv for kv in combo]
            row = {"settings": settings, "files": {}}
            total = 0.0
            for path in a.files:
                out = os.path.join(tmp, "e.json")
                cmd = [a.skel, "eval", path, "--markerset", a.markerset, "--predictors", "ukf",
                       "--seed", a.seed, "--json", out]
                for s in settings:
                    cmd += ["--set", s]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                rows = json.load(open(out))["rows"]
                by = {(r["kind"], r["length"]): r["rmse"] for r in rows if r["method"] == "ukf"}
                row["files"][os.path.basename(path)] = {k: by[(k, "all")] for k in ("single", "pair", "segment", "all")}
                total += by[("all", "all")]
            row["mean_all"] = total / len(a.files)
            results.append(row)
            print("%8.2f  %s  %s" % (row["mean_all"], " ".join(settings) or "(defaults)",
                                     "  ".join("%s: %s" % (f, " ".join("%s=%.1f" % kv for kv in v.items()))
                                               for f, v in row["files"].items())), flush=True)
    best = min(results, key=lambda r: r["mean_all"])
    print("best: %s (mean overall RMSE %.2f mm)" % (" ".join(best["settings"]) or "(defaults)", best["mean_all"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
