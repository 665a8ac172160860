#!/usr/bin/env bash
# Sets up, builds and runs every test: the README's second command, and what CI runs.
# Release build with the full suite, then the same suite under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/check-standalone.sh
scripts/install-deps.sh
jobs=$(nproc)

# The Release build also builds and tests the MPI driver (POINTVIS_MPI, off by default), whose
# tests run `mpirun` on a few small clouds; the sanitizer build leaves it out (OpenMPI's own
# allocations would read as leaks).
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPOINTVIS_MPI=ON
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs"

if [[ "${POINTVIS_SKIP_SANITIZERS:-0}" != 1 ]]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOINTVIS_SANITIZE=ON \
    -DPOINTVIS_BUILD_BENCH=OFF -DPOINTVIS_MPI=OFF
  cmake --build build-asan -j "$jobs"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs"
fi
