#!/bin/sh
# Issue 13's whole-command targets in one run (bench/targets.py), printed as a Markdown table.
# Usage: bench/targets.sh [BUILD_DIR] [targets.py options...]
#   bench/targets.sh build --base /tmp/old/pointvis --reps 5
#   bench/targets.sh build --write docs/performance-targets.md   (the page docs/performance.md links)
# Runs Debian's /usr/bin/python3 (numpy, python3-open3d).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=build
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then build=$1; shift; fi
case $build in /*) ;; *) build=$root/$build ;; esac
if [ ! -x "$build/cli/pointvis" ]; then
  echo "targets.sh: no CLI at $build/cli/pointvis (build the pointvis_cli target)" >&2; exit 2
fi
PYTHONDONTWRITEBYTECODE=1 exec /usr/bin/python3 "$root/bench/targets.py" --pointvis "$build/cli/pointvis" --build "$build" "$@"
