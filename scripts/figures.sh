#!/usr/bin/env bash
# Sets up, builds and runs the main job: the paper's figure sequence for the bundled dragon and
# Spot, written to out/figures/ (open out/figures/index.html).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
cmake --build build -j "$(nproc)" --target pointvis_cli
build/cli/pointvis figures -o out/figures
echo "open out/figures/index.html"
