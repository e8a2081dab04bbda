#!/usr/bin/env bash
# The main job, for now: build `skel`, make a recording of the built-in procedural performer
# wearing the PhaseSpace 47-marker suit (walking, arm swing, a kick, a crouch, occlusion gaps),
# and inspect it. Needs nothing outside the project.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash tools/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build/release -j "$(nproc)" --target skel
mkdir -p build/demo
skel=build/release/tools/skel
"$skel" synth --procedural walk --markerset config/markersets/phasespace-47.toml \
        --out build/demo/performer.c3d --seconds 10 --gaps 20 --seed 1
"$skel" inspect build/demo/performer.c3d
