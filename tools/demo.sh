#!/usr/bin/env bash
# The main job, for now: build `skel`, make a recording of the built-in procedural performer
# wearing the PhaseSpace 47-marker suit (walking, arm swing, a kick, a crouch, occlusion gaps),
# inspect it, solve it frame by frame (gap-free markers, segment poses, joint centres) and print
# the joints' bone lengths. Needs nothing outside the project.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash tools/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build/release -j "$(nproc)" --target skel
mkdir -p build/demo
skel=build/release/tools/skel
"$skel" synth --procedural walk --markerset config/markersets/phasespace-47.toml \
        --out build/demo/performer.c3d --seconds 14 --gaps 20 --seed 1
"$skel" inspect build/demo/performer.c3d
"$skel" solve build/demo/performer.c3d --markerset config/markersets/phasespace-47.toml \
        --markers-out build/demo/markers.csv --joints-out build/demo/joints.csv \
        --segments-out build/demo/segments.csv
"$skel" joints build/demo/joints.csv
