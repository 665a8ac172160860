#!/usr/bin/env bash
# Sets up, builds and runs the main job: the paper's figure sequence for the bundled dragon and
# Spot, written to out/figures/ (open out/figures/index.html).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target pointvis_cli
build/cli/pointvis figures -o out/figures
echo "open out/figures/index.html"
