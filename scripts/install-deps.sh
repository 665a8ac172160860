#!/usr/bin/env bash
# Installs every Debian 12 package the build, the tests and the tools need. Idempotent.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libstb-dev libtinyobjloader-dev
  libnanoflann-dev libeigen3-dev libtbb-dev libembree-dev liblzf-dev
  clang libclang-rt-14-dev
  python3 python3-dev python3-numpy python3-pytest pybind11-dev
  python3-open3d
  libcpp-httplib-dev chromium nodejs
  # pip install --no-build-isolation . (setup.py) into a virtual environment, offline
  python3-pip python3-setuptools python3-wheel python3-venv
  # CI's clang build (ASan+UBSan, libFuzzer) and a compiler cache shared by its builds
  clang libclang-rt-dev ccache
  # cpack -G DEB: Depends from dpkg-shlibdeps, which needs file
  dpkg-dev file
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

# npm ships with Node.js from some sources and as Debian's own package otherwise.
if ! command -v npm >/dev/null; then
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends npm
fi
# The viewer's browser test drives chromium with puppeteer-core, pinned in its package-lock.json.
browser_test="$(cd "$(dirname "$0")/.." && pwd)/tests/viewer/browser"
pinned=$(node -p "require('$browser_test/package.json').dependencies['puppeteer-core']")
installed=$(node -p "try { require('$browser_test/node_modules/puppeteer-core/package.json').version } catch { '' }")
if [[ "$installed" != "$pinned" ]]; then
  (cd "$browser_test" && npm ci --no-audit --no-fund)
fi
