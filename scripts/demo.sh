#!/usr/bin/env bash
# Sets up, builds and runs the main job on the small default example.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/examples/recoat-settle-demo --out demo-output "$@"
