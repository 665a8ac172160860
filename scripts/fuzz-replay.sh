#!/usr/bin/env bash
# Builds the libFuzzer targets with clang under ASan + UBSan (POINTVIS_BUILD_FUZZ, in build-fuzz/)
# and replays every corpus once: each file of tests/corpus/<corpus> through its parser, which must
# parse it or throw pointvis::Error (anything else fails the run). With an argument N, each target
# then fuzzes for N more seconds, starting from a copy of its corpora (tests/corpus is not changed).
#   scripts/fuzz-replay.sh        # replay only: a few minutes on 2 cores, for CI
#   scripts/fuzz-replay.sh 60     # and a minute of fuzzing per target
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-0}"
jobs=$(nproc)
build=build-fuzz

CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOINTVIS_BUILD_FUZZ=ON \
  -DPOINTVIS_BUILD_TESTS=OFF -DPOINTVIS_BUILD_CLI=OFF -DPOINTVIS_BUILD_BENCH=OFF -DPOINTVIS_BUILD_PYTHON=OFF >/dev/null

# target, its corpora (folders of tests/corpus, comma-separated) and options: the table fuzz/CMakeLists.txt
# writes, so that the mapping lives in one place.
declare -A corpora=() options=()
while read -r t dirs opts; do
  corpora[$t]=${dirs//,/ }
  options[$t]=${opts:-}
done < "$build/fuzz/targets.txt"

targets=()
for t in "${!corpora[@]}"; do targets+=("pointvis_${t}_fuzz"); done
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in $(printf '%s\n' "${!corpora[@]}" | sort); do
  dirs=()
  for c in ${corpora[$t]}; do dirs+=("tests/corpus/$c"); done
  # -runs=0 over folders: every file once, then stop.
  if ! "$build/fuzz/pointvis_${t}_fuzz" ${options[$t]:-} -rss_limit_mb=2048 -runs=0 "${dirs[@]}" \
       > "$build/replay_${t}.log" 2>&1; then
    echo "FAILED replay: $t (log: $build/replay_${t}.log)"
    tail -20 "$build/replay_${t}.log"
    status=1
    continue
  fi
  echo "replayed: $t ($(grep -o 'INITED.*' "$build/replay_${t}.log" | head -1))"
  if [[ "$seconds" -gt 0 ]]; then
    work=$(mktemp -d)
    for d in "${dirs[@]}"; do find "$d" -maxdepth 1 -type f -size -64k -exec cp -t "$work" {} +; done
    if ! "$build/fuzz/pointvis_${t}_fuzz" ${options[$t]:-} -rss_limit_mb=2048 -max_len=4096 \
         -max_total_time="$seconds" -artifact_prefix="$build/crash_${t}_" "$work" > "$build/fuzz_${t}.log" 2>&1; then
      echo "FAILED fuzzing: $t (log: $build/fuzz_${t}.log; the input is $build/crash_${t}_*)"
      tail -20 "$build/fuzz_${t}.log"
      status=1
    else
      echo "fuzzed: $t for ${seconds} s ($(grep -oE '^#[0-9]+ +DONE.*exec/s: [0-9]+' "$build/fuzz_${t}.log" || true))"
    fi
    rm -rf "$work"
  fi
done
exit "$status"
