#!/bin/sh
# Times pointvis' visibility against Open3D's hidden point removal in one run (bench/compare.py).
# Builds nothing. Usage: bench/compare.sh [BUILD_DIR] [compare.py options...]
#   bench/compare.sh build --quick --out /tmp/compare.json
# BUILD_DIR (default: build) must hold the Python module (BUILD/python/pointvis*.so) and the CLI
# (BUILD/cli/pointvis). Runs Debian's /usr/bin/python3, which has numpy and python3-open3d.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=build
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then build=$1; shift; fi
case $build in /*) ;; *) build=$root/$build ;; esac
if ! ls "$build"/python/pointvis*.so >/dev/null 2>&1; then
  echo "compare.sh: no Python module in $build/python (build the pointvis_python target)" >&2; exit 2
fi
if [ ! -x "$build/cli/pointvis" ]; then
  echo "compare.sh: no CLI at $build/cli/pointvis (build the pointvis_cli target)" >&2; exit 2
fi
PYTHONPATH=$build/python${PYTHONPATH:+:$PYTHONPATH} PYTHONDONTWRITEBYTECODE=1 \
  exec /usr/bin/python3 "$root/bench/compare.py" --pointvis "$build/cli/pointvis" "$@"
