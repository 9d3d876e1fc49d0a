#!/usr/bin/env bash
# Sets up, builds and runs the main job on the small default example: one recoating pass of the
# paper's reference powder over a reduced bed (examples/quick.json, about a minute on 2 cores).
# Results: quick-output/metrics.json and quick-output/particles.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/runner/recoat run examples/quick.json -o quick-output "$@"
