#!/usr/bin/env bash
# Sets up, builds and runs every check: the README's second command, and what CI runs (.ci/run).
#   1. the clone stands alone; every source is listed in CMake
#   2. Release build (GCC, warnings as errors): the full suite, C++ and Python
#   3. cmake --install into a temporary prefix: a separate project (examples/consumer) finds it
#      with find_package, builds and runs; the installed CLI draws the figures from its bundled
#      data; pointvis as a subproject keeps its warning and sanitizer flags to itself
#   4. pip install --no-build-isolation . into a fresh virtual environment; the pytest suite
#      against that installed copy
#   5. cpack -G DEB: the packages' contents and Depends, checked and run
#   6. clang build with ASan + UBSan and the fuzzers: the full suite under the sanitizers, and
#      every fuzzer over its seed corpus (POINTVIS_SKIP_SANITIZERS=1 skips this step)
# Builds reuse a compiler cache (ccache, when installed).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
scripts/check-standalone.sh
scripts/check-sources-listed.sh
scripts/install-deps.sh
jobs=$(nproc)
export CMAKE_BUILD_PARALLEL_LEVEL=$jobs CTEST_PARALLEL_LEVEL=$jobs
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
scratch=$(mktemp -d "${TMPDIR:-/tmp}/pointvis-test.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
step_start=$SECONDS
step() {
  echo "== test.sh: $1 (after $((SECONDS - step_start)) s)"
}

step "Release build, warnings as errors"
# Debian's python3 is the interpreter install-deps.sh gave numpy and pytest to.
# It also builds and tests the MPI driver (POINTVIS_MPI, off by default), whose tests run `mpirun`
# on a few small clouds; the sanitizer build leaves it out (OpenMPI's own allocations would read as
# leaks).
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPOINTVIS_WARNINGS_AS_ERRORS=ON \
  -DPOINTVIS_MPI=ON -DPython3_EXECUTABLE=/usr/bin/python3 "${launcher[@]}"
cmake --build build
ctest --test-dir build --output-on-failure

step "install, then a separate project against the installed tree"
prefix=$scratch/prefix
cmake --install build --prefix "$prefix"
cmake -S examples/consumer -B "$scratch/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" "${launcher[@]}"
cmake --build "$scratch/consumer"
"$scratch/consumer/two_planes" "$scratch/consumer/two_planes.png"
(cd "$scratch" && "$prefix/bin/pointvis" figures -o "$scratch/figures")
test -s "$scratch/figures/index.html"
# As a subproject: only the library, and none of its flags on the parent's own files.
cmake -S examples/consumer -B "$scratch/subproject" -G Ninja -DPOINTVIS_SOURCE_DIR="$root" \
  -DPOINTVIS_SANITIZE=ON -DPOINTVIS_WARNINGS_AS_ERRORS=ON -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
/usr/bin/python3 - "$scratch/subproject" <<'EOF'
import json, subprocess, sys
build = sys.argv[1]
targets = subprocess.run(["ninja", "-C", build, "-t", "targets", "all"], check=True,
                         capture_output=True, text=True).stdout
extra = [t for t in ("pointvis_tests", "pointvis_cli", "pointvis_bench", "pointvis_python")
         if f"\n{t}:" in "\n" + targets]
commands = {c["file"]: c["command"] for c in json.load(open(f"{build}/compile_commands.json"))}
own = next(c for f, c in commands.items() if f.endswith("two_planes.cpp"))
library = next(c for f, c in commands.items() if f.endswith("src/core/camera.cpp"))
leaked = [flag for flag in ("-fsanitize", "-Werror", "-Wall") if flag in own]
problems = []
if extra: problems.append(f"a subproject pointvis builds {extra}")
if leaked: problems.append(f"the parent's own file gets {leaked}: {own}")
if "-fsanitize" not in library: problems.append("the check is void: the library itself has no -fsanitize")
if problems: sys.exit("subproject check: " + "; ".join(problems))
print("subproject check: only the library is built; its warning and sanitizer flags stay on it")
EOF

step "pip install into a fresh virtual environment, pytest against the installed copy"
/usr/bin/python3 -m venv --system-site-packages "$scratch/venv"
# The Release build's flags, so that the compiler cache serves the library's objects.
CMAKE_ARGS="-DPOINTVIS_WARNINGS_AS_ERRORS=ON ${launcher[*]}" \
  "$scratch/venv/bin/pip" install --no-build-isolation --no-index --progress-bar off .
# From outside the clone, with no PYTHONPATH: the copy in the environment is the one imported.
(cd "$scratch" && env -u PYTHONPATH PYTHONDONTWRITEBYTECODE=1 "$scratch/venv/bin/python" \
  "$root/scripts/check-python-install.py")
(cd "$scratch" && env -u PYTHONPATH PYTHONDONTWRITEBYTECODE=1 "$scratch/venv/bin/python" \
  -m pytest -q -p no:cacheprovider "$root/python/tests")

step "Debian packages"
(cd build && rm -f ./*.deb && cpack -G DEB)
runtime_deb=$(ls build/pointvis_*.deb) dev_deb=$(ls build/libpointvis-dev_*.deb)
for deb in "$runtime_deb" "$dev_deb"; do dpkg-deb -I "$deb"; done
runtime_files=$(dpkg-deb -c "$runtime_deb") dev_files=$(dpkg-deb -c "$dev_deb")
echo "$runtime_files"
echo "$dev_files"
grep -q ' ./usr/bin/pointvis$' <<<"$runtime_files"
grep -q ' ./usr/share/pointvis/data/dragon_res2.ply$' <<<"$runtime_files"
grep -q ' ./usr/lib/pointvis/libpointvis_http.so$' <<<"$runtime_files"
grep -q ' ./usr/lib/cmake/pointvis/pointvis-config.cmake$' <<<"$dev_files"
grep -q ' ./usr/include/pointvis/pointvis.h$' <<<"$dev_files"
depends=$(dpkg-deb -f "$runtime_deb" Depends)
echo "Depends: $depends"
grep -q libembree3 <<<"$depends"
# Its Depends resolve on this system, and the packaged CLI finds its packaged data.
apt-get install --simulate "./$runtime_deb" "./$dev_deb" >/dev/null
dpkg-deb -x "$runtime_deb" "$scratch/deb"
(cd "$scratch" && "$scratch/deb/usr/bin/pointvis" figures -o "$scratch/deb-figures")
# The packaged `view` finds its web server module (lib/pointvis, loaded when it starts): it
# prints its address, then serves until the timeout stops it.
served=$(timeout 5 "$scratch/deb/usr/bin/pointvis" view "$root/data/spot.ply" --port 0 2>&1 || true)
grep -q 'open http://127.0.0.1:' <<<"$served" || { echo "$served"; exit 1; }

if [[ "${POINTVIS_SKIP_SANITIZERS:-0}" != 1 ]]; then
  step "clang build: ASan + UBSan suite, fuzzers over their corpora"
  cmake -S . -B build-clang -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DPOINTVIS_SANITIZE=ON \
    -DPOINTVIS_BUILD_FUZZ=ON -DPOINTVIS_BUILD_BENCH=OFF "${launcher[@]}"
  cmake --build build-clang
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-clang --output-on-failure
fi
step "all checks passed"
