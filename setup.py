"""Builds the Python module `pointvis` with the project's CMake build, for `pip install`.

    python3 -m venv --system-site-packages ~/.venvs/pointvis
    ~/.venvs/pointvis/bin/pip install --no-build-isolation .

The module is the same one `cmake --build build --target pointvis_python` makes: CMake is
configured in build-python/ with only the library and the module (no tests, CLI or benchmarks),
for the interpreter running this script, and the built file is copied into the wheel. The folder
is kept, so a second install rebuilds only what changed. CMAKE_ARGS
(environment, shell words) adds configure options, e.g.
CMAKE_ARGS="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache".
"""
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def project_version():
    """The version in CMakeLists.txt's project() call, the project's one statement of it."""
    text = (ROOT / "CMakeLists.txt").read_text(encoding="utf-8")
    match = re.search(r"project\(\s*pointvis\s+VERSION\s+([0-9]+(?:\.[0-9]+)*)", text)
    if not match:
        sys.exit("setup.py: no 'project(pointvis VERSION x.y.z' in CMakeLists.txt")
    return match.group(1)


class CMakeBuild(build_ext):
    """Configures and builds the pointvis_python target, then copies the module to where
    setuptools expects the extension."""

    def build_extension(self, ext):
        cmake = shutil.which("cmake")
        if cmake is None:
            sys.exit("setup.py: cmake not found (Debian: apt install cmake ninja-build)")
        build_dir = ROOT / "build-python"
        configure = [
            cmake, "-S", str(ROOT), "-B", str(build_dir),
            "-DCMAKE_BUILD_TYPE=Release",
            f"-DPython3_EXECUTABLE={sys.executable}",
            "-DPOINTVIS_BUILD_PYTHON=ON",
            "-DPOINTVIS_BUILD_TESTS=OFF", "-DPOINTVIS_BUILD_CLI=OFF", "-DPOINTVIS_BUILD_BENCH=OFF",
            "-DPOINTVIS_INSTALL=OFF",
            # The wheel holds the module alone: libpointvis goes inside it.
            "-DBUILD_SHARED_LIBS=OFF",
        ]
        if not (build_dir / "CMakeCache.txt").exists() and shutil.which("ninja"):
            configure += ["-G", "Ninja"]
        configure += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        build = [cmake, "--build", str(build_dir), "--target", "pointvis_python"]
        if "CMAKE_BUILD_PARALLEL_LEVEL" not in os.environ:
            build += ["--parallel", str(os.cpu_count() or 1)]
        subprocess.run(configure, check=True)
        subprocess.run(build, check=True)

        built = Path((build_dir / "python" / "module_path.txt").read_text(encoding="utf-8").strip())
        target = Path(self.get_ext_fullpath(ext.name))
        if built.name != target.name:
            sys.exit(f"setup.py: CMake built {built.name} but this Python expects {target.name}")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    version=project_version(),
    ext_modules=[Extension("pointvis", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    # Apart from the CMake build folders developers use (build/, build-asan/, ...); setuptools'
    # own files go below the CMake folder, build-python/.
    options={"build": {"build_base": "build-python/setuptools"}},
    zip_safe=False,
)
