#!/usr/bin/env bash
# Every tracked C++ source must be named by the CMakeLists.txt of its folder (the nearest one
# above it), since CMake lists sources instead of globbing them: a test file left out would
# otherwise never be built or run, and nobody would notice. Fails naming each file left out.
set -euo pipefail
cd "$(dirname "$0")/.."
missing=0
while IFS= read -r file; do
  dir=$(dirname "$file")
  while [[ ! -f "$dir/CMakeLists.txt" && "$dir" != . ]]; do dir=$(dirname "$dir"); done
  relative=${file#"$dir"/}
  pattern="(^|[[:space:](])$(printf '%s' "$relative" | sed 's/[.]/[.]/g')($|[[:space:])])"
  if ! grep -qE "$pattern" "$dir/CMakeLists.txt"; then
    echo "check-sources-listed: $file is not listed in $dir/CMakeLists.txt" >&2
    missing=1
  fi
done < <(git ls-files -- '*.cpp' '*.cc' '*.c' ':!:tests/corpus/**')
if ((missing)); then exit 1; fi
echo "check-sources-listed: every tracked source is listed in its CMakeLists.txt"
