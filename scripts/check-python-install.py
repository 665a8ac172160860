#!/usr/bin/env python3
"""Checks an installed `pointvis` module (run it with the interpreter it was installed for, from
outside the clone): it is imported from that interpreter's site-packages rather than a build tree,
its __version__ is the project version (CMakeLists.txt), and every public function, class and
method has a docstring beyond pybind11's signature line. Exit 1 naming what is wrong."""
import inspect
import re
import site
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def doc_text(obj):
    """The docstring without the signature lines pybind11 writes first ("name(args) -> ret")."""
    name = getattr(obj, "__name__", "")
    lines = [line for line in (obj.__doc__ or "").splitlines() if line.strip()]
    return [line for line in lines if not (name and line.startswith(name + "("))
            and not re.match(r"^\d+\. " + re.escape(name) + r"\(", line)
            and line.strip() != "Overloaded function."]


def main():
    import pointvis

    problems = []
    where = Path(pointvis.__file__).resolve()
    site_dirs = [Path(p).resolve() for p in site.getsitepackages()]
    if not any(d in where.parents for d in site_dirs):
        problems.append(f"pointvis was imported from {where}, not from this interpreter's "
                        f"site-packages ({', '.join(map(str, site_dirs))})")
    version = re.search(r"project\(\s*pointvis\s+VERSION\s+([0-9.]+)",
                        (ROOT / "CMakeLists.txt").read_text(encoding="utf-8")).group(1)
    if getattr(pointvis, "__version__", None) != version:
        problems.append(f"pointvis.__version__ is {getattr(pointvis, '__version__', None)!r}, "
                        f"the project version is {version!r}")
    if not (pointvis.__doc__ or "").strip():
        problems.append("the module has no docstring")

    undocumented = []
    for name, obj in sorted(vars(pointvis).items()):
        if name.startswith("_") or not callable(obj):
            continue
        if not doc_text(obj):
            undocumented.append(name)
        if inspect.isclass(obj):
            for member, value in sorted(vars(obj).items()):
                if member.startswith("_") or isinstance(value, property) or not callable(getattr(obj, member)):
                    continue
                if not doc_text(getattr(obj, member)):
                    undocumented.append(f"{name}.{member}")
    if undocumented:
        problems.append("no docstring: " + ", ".join(undocumented))

    for p in problems:
        print(f"check-python-install: {p}", file=sys.stderr)
    if problems:
        return 1
    print(f"check-python-install: pointvis {pointvis.__version__} from {where}; every public "
          "function, class and method has a docstring")
    return 0


if __name__ == "__main__":
    sys.exit(main())
