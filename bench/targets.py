#!/usr/bin/env python3
"""Issue 13's whole-command targets, measured side by side in one run; prints the targets table.

Makes a million points sampled on the bundled dragon (with normals, and a copy without), a framing
camera, and a ring of look-at cameras around the cloud, then times whole processes
(wall clock and CPU, /usr/bin/time semantics via os.wait4) of:
  pointvis visible CLOUD --camera CAM --mask M.txt  (surface and pixel mode; -o OUT.ply)
  pointvis visible CLOUD --cameras CAMS --out-dir DIR  (1000 views, surface and pixel mode)
  Open3D: read the same PLY, hidden_point_removal at the best radius (docs/accuracy.md), write the mask
for the build's CLI and, with --base, another pointvis binary (the one before a change), runs
interleaved so both see the same machine state. Medians of --reps runs.

With --build (targets.sh passes it) also the library rows and the rest of issue 13's targets:
  Open3D estimate_normals (16 nearest) + hidden_point_removal on the copy without normals
  build/bench/pointvis_bench: compute_visible_mask on the 100,250-point dragon at 1024^2, 2 threads
  pointvis bench: the depth pass on 10^7 points against the memory-bandwidth bound it measures
  bench/python_call.py: pointvis.visible() against the C++ calls on the same arrays
and prints the targets table, each target marked met or not from these figures. --write FILE
writes both tables with the machine and the commands as a Markdown page (docs/performance-targets.md).

  bench/targets.sh build --base /path/to/old/pointvis --reps 5
  bench/targets.sh build --write docs/performance-targets.md
"""
import argparse
import json
import math
import os
import pathlib
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def timed(cmd, env=None):
    """Runs cmd; returns (wall s, user + sys s)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))}: exit {os.waitstatus_to_exitcode(status)}\n{err}")
    return wall, usage.ru_utime + usage.ru_stime


def ply_positions_bounds(path, strip_to):
    """Bounds of a float-only binary PLY's x, y, z; writes its positions alone to `strip_to`."""
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            line = f.readline()
            if not line:
                raise SystemExit(f"{path}: no end_header")
            header += line
        lines = header.split(b"\n")
        n = int(next(l for l in lines if l.startswith(b"element vertex")).split()[2])
        props = [l for l in lines if l.startswith(b"property")]
        if not all(p.split()[1] == b"float" for p in props):
            raise SystemExit(f"{path}: expected float properties only")
        import numpy as np
        data = np.frombuffer(f.read(n * 4 * len(props)), dtype="<f4").reshape(n, len(props))
    xyz = np.ascontiguousarray(data[:, :3])
    with open(strip_to, "wb") as f:
        f.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\n"
                "property float x\nproperty float y\nproperty float z\nend_header\n".encode())
        f.write(xyz.tobytes())
    p = xyz.astype(np.float64)
    return p.min(axis=0), p.max(axis=0)


def cameras(lo, hi, views):
    centre = (lo + hi) / 2
    radius = float(math.dist(lo.tolist(), hi.tolist())) / 2
    d = [0.35, 0.25, 1.0]
    norm = math.sqrt(sum(x * x for x in d))
    one = dict(width=1024, height=1024, eye=[c + 2.5 * radius * x / norm for c, x in zip(centre, d)],
               target=centre.tolist(), up=[0, 1, 0], fov_y_deg=40)
    ring, golden = [], math.pi * (3 - math.sqrt(5))
    distance = 1.05 * radius / math.sin(math.radians(20))
    for i in range(views):
        y = 1 - 2 * (i + 0.5) / views
        r, t = math.sqrt(1 - y * y), golden * i
        eye = [centre[0] + distance * r * math.cos(t), centre[1] + distance * y, centre[2] + distance * r * math.sin(t)]
        ring.append(dict(width=1024, height=1024, eye=eye, target=centre.tolist(),
                         up=[0, 0, 1] if abs(y) > 0.99 else [0, 1, 0], fov_y_deg=40))
    return one, ring


# Open3D's side: read, (with a 5th argument "estimate") estimate_normals from the 16 nearest as
# pointvis normals does, hidden_point_removal, write the mask. Without normals the row compares
# with `pointvis visible` on the same file without normals.
OPEN3D_SCRIPT = r"""
import sys, json, numpy as np, open3d as o3d
cloud, camera, exponent, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
pcd = o3d.io.read_point_cloud(cloud)
if len(sys.argv) > 5 and sys.argv[5] == "estimate":
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
cam = json.load(open(camera))
pts = np.asarray(pcd.points)
diameter = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
_, index = pcd.hidden_point_removal(np.asarray(cam["eye"], dtype=np.float64), diameter * 10.0 ** exponent)
mask = np.zeros(len(pts), dtype=np.uint8)
mask[np.asarray(index, dtype=np.int64)] = 1
with open(out, "w") as f:
    f.write("".join("1\n" if v else "0\n" for v in mask))
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pointvis", required=True, help="the CLI to measure")
    parser.add_argument("--base", help="another pointvis CLI measured in the same run (e.g. before a change)")
    parser.add_argument("--mesh", default=str(ROOT / "data" / "dragon_res2.ply"))
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--views", type=int, default=1000)
    parser.add_argument("--reps", type=int, default=5, help="runs of each one-view command (median)")
    parser.add_argument("--batch-reps", type=int, default=1, help="runs of each many-view command")
    parser.add_argument("--no-normals-reps", type=int, default=3,
                        help="runs of the one-view command on the cloud without normals (median)")
    parser.add_argument("--no-open3d", action="store_true")
    parser.add_argument("--no-normals-rows", action="store_true", help="skip the clouds without normals")
    parser.add_argument("--o3d-reps", type=int, default=3, help="runs of the Open3D script (median)")
    parser.add_argument("--o3d-exponent", type=float, default=3.5)
    parser.add_argument("--tmp", help="work folder (default: a new temporary one)")
    parser.add_argument("--build", help="build folder: also the library, bandwidth and Python rows, and the targets table")
    parser.add_argument("--lib-reps", type=int, default=9, help="repetitions of the library benchmarks (median)")
    parser.add_argument("--write", help="write the tables as a Markdown page to this file")
    parser.add_argument("--base-label", help="what --base is, for the page (e.g. the commit it was built from)")
    args = parser.parse_args()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())

    work = pathlib.Path(args.tmp or tempfile.mkdtemp(prefix="pointvis-targets-"))
    work.mkdir(parents=True, exist_ok=True)
    cloud, bare = work / "cloud.ply", work / "bare.ply"
    subprocess.run([args.pointvis, "sample", args.mesh, "-n", str(args.points), "-o", str(cloud), "--seed", "1", "-q"], check=True)
    lo, hi = ply_positions_bounds(cloud, strip_to=bare)
    one, ring = cameras(lo, hi, args.views)
    (work / "cam.json").write_text(json.dumps(one))
    (work / "cams.json").write_text(json.dumps(ring))

    binaries = [("after", args.pointvis)] + ([("before", args.base)] if args.base else [])
    size = "1M" if args.points == 1_000_000 else f"{args.points:,}"
    rows = []  # (label, command template, reps)
    for mode in ("surface", "pixel"):
        rows.append((f"one view, {size} points with normals, {mode}, --mask",
                     ["visible", str(cloud), "--camera", str(work / "cam.json"), "--mask", str(work / "m.txt"), "--mode", mode, "-q"],
                     args.reps))
    rows.append((f"one view, {size} points with normals, surface, -o OUT.ply",
                 ["visible", str(cloud), "--camera", str(work / "cam.json"), "-o", str(work / "out.ply"), "-q"], args.reps))
    if not args.no_normals_rows and bare.exists():
        rows.append((f"one view, {size} points without normals, surface, --mask",
                     ["visible", str(bare), "--camera", str(work / "cam.json"), "--mask", str(work / "m.txt"), "-q"],
                     args.no_normals_reps))
    for mode in ("surface", "pixel"):
        rows.append((f"{args.views} views, {size} points with normals, {mode}, bits masks",
                     ["visible", str(cloud), "--cameras", str(work / "cams.json"), "--out-dir", str(work / f"views-{mode}"),
                      "--mode", mode, "-q"], args.batch_reps))

    results = {}
    for label, cmd, reps in rows:
        for r in range(reps):
            for name, binary in binaries:  # interleaved: both see the same machine state
                print(f"{label} [{name}] {r + 1}/{reps}", file=sys.stderr, flush=True)
                results.setdefault((label, name), []).append(timed([binary] + cmd))
                print(f"  wall {results[(label, name)][-1][0]:.3f} s, cpu {results[(label, name)][-1][1]:.3f} s",
                      file=sys.stderr, flush=True)
    o3d_normals_label = "Open3D estimate_normals"
    if not args.no_open3d:
        script = work / "hpr.py"
        script.write_text(OPEN3D_SCRIPT)
        for r in range(args.o3d_reps):
            print(f"Open3D HPR {r + 1}", file=sys.stderr, flush=True)
            results.setdefault(("Open3D HPR", "o3d"), []).append(
                timed(["/usr/bin/python3", str(script), str(cloud), str(work / "cam.json"), str(args.o3d_exponent),
                       str(work / "hpr.txt")]))
        if not args.no_normals_rows and bare.exists():
            print("Open3D estimate_normals + HPR", file=sys.stderr, flush=True)
            results[(o3d_normals_label, "o3d")] = [
                timed(["/usr/bin/python3", str(script), str(bare), str(work / "cam.json"), str(args.o3d_exponent),
                       str(work / "hpr_normals.txt"), "estimate"])]

    library = measure_library(args, work) if args.build else None

    def med(key, k):
        return statistics.median(t[k] for t in results[key])

    out = []
    out.append("| command | " + " | ".join(f"{n} wall s | {n} cpu s" for n, _ in binaries) +
               (" | before / after (wall) |" if args.base else " |") + (" x Open3D (wall) |" if not args.no_open3d else ""))
    out.append("|---|" + "---:|" * (2 * len(binaries)) + ("---:|" if args.base else "") + ("---:|" if not args.no_open3d else ""))
    o3d = med(("Open3D HPR", "o3d"), 0) if not args.no_open3d else None
    o3d_normals = med((o3d_normals_label, "o3d"), 0) if (o3d_normals_label, "o3d") in results else None
    for label, _, reps in rows:
        cells = [f"{med((label, n), 0):.3f} | {med((label, n), 1):.3f}" for n, _ in binaries]
        line = f"| {label} ({reps} run{'' if reps == 1 else 's'}) | " + " | ".join(cells)
        if args.base:
            line += f" | {med((label, 'before'), 0) / med((label, 'after'), 0):.2f}"
        if o3d is not None:
            against = o3d_normals if "without normals" in label else o3d
            line += f" | {against / med((label, 'after'), 0):.1f}" if "one view" in label and against else " | -"
        out.append(line + " |")
    filler = " - | - |" * (len(binaries) - 1) + (" - |" if args.base else "")
    if o3d is not None:
        out.append(f"| Open3D 0.16 read_point_cloud + hidden_point_removal (d x 10^{args.o3d_exponent:g}) + mask, same file "
                   f"({len(results[('Open3D HPR', 'o3d')])} run{'' if len(results[('Open3D HPR', 'o3d')]) == 1 else 's'}) | {o3d:.3f} | {med(('Open3D HPR', 'o3d'), 1):.3f} |" +
                   filler + " 1 |")
    if o3d_normals is not None:
        out.append(f"| Open3D 0.16 read_point_cloud + estimate_normals (KNN 16) + hidden_point_removal + mask, the file "
                   f"without normals (1 run) | {o3d_normals:.3f} | {med((o3d_normals_label, 'o3d'), 1):.3f} |" + filler + " 1 |")
    measured = "\n".join(out)
    print(measured)

    targets = None
    if library is not None:
        targets = targets_table(args, results, library, o3d, o3d_normals, med)
        print()
        print(targets)
    if args.write:
        write_page(args, started, measured, targets, library)
    print(f"\nwork folder: {work}", file=sys.stderr)


def measure_library(args, work):
    """The library rows: pointvis_bench on the dragon, pointvis bench's depth pass, the Python call."""
    build = pathlib.Path(args.build).resolve()
    lib = {}
    bench = build / "bench" / "pointvis_bench"
    if bench.exists():
        print("pointvis_bench: the dragon at 1024^2, 2 threads", file=sys.stderr, flush=True)
        out = subprocess.run([str(bench), "--benchmark_filter=BM_VisibleMaskDragon/size:1024/threads:2/surface:./spatial:1",
                              f"--benchmark_repetitions={args.lib_reps}", "--benchmark_format=json"],
                             check=True, capture_output=True, text=True)
        times = {}
        for b in json.loads(out.stdout)["benchmarks"]:
            if b.get("run_type", "iteration") == "iteration":
                mode = "surface" if "surface:1" in b["run_name"] else "pixel"
                scale = {"us": 1e-3, "ms": 1.0, "ns": 1e-6}[b["time_unit"]]
                times.setdefault(mode, []).append(b["real_time"] * scale)
        for mode, t in times.items():
            lib[f"dragon {mode} ms"] = statistics.median(t)
    print("pointvis bench: the depth pass on 10^7 points", file=sys.stderr, flush=True)
    table = work / "bench.json"
    subprocess.run([args.pointvis, "bench", "--points", "1e7", "--sizes", "1024", "--threads", "2", "--modes", "pixel",
                    "--repeat", "5", "--json", str(table)], check=True, stdout=subprocess.DEVNULL)
    report = json.loads(table.read_text())
    bound = report["machine"]["read_gb_per_s_all_threads"] * 1e9 / 24  # points/s: 24 bytes read per point
    rows = [r for r in report["rows"] if r["cloud"] == "dragon-sampled"]
    if rows:
        depth_rate = rows[0]["points"] / (rows[0]["ms_depth_median"] / 1e3)
        lib["depth pass M points/s"] = depth_rate / 1e6
        lib["bandwidth bound M points/s"] = bound / 1e6
        lib["bandwidth GB/s"] = report["machine"]["read_gb_per_s_all_threads"]
    python_module = build / "python"
    if python_module.exists() and bench.exists():
        print("bench/python_call.py", file=sys.stderr, flush=True)
        result = work / "python_call.json"
        subprocess.run(["/usr/bin/python3", str(ROOT / "bench" / "python_call.py"), "--build", str(build), "--reps", "5",
                        "--rounds", "7", "--json", str(result)], check=True, stdout=subprocess.DEVNULL)
        calls = json.loads(result.read_text())["rows"]
        lib["python ratios"] = [(r["mode"], r["threads"], r["python_over_mask"]) for r in calls]
    return lib


def targets_table(args, results, lib, o3d, o3d_normals, med):
    """Issue 13's targets against this run's figures, each marked met or not."""
    def after(label):
        key = (label, "after")
        return med(key, 0) if key in results else None

    # The targets are for 10^6 points and 1000 views; a smaller run says so instead of a verdict.
    size = "1M" if args.points == 1_000_000 else f"{args.points:,}"
    full = args.points == 1_000_000 and args.views >= 1000

    def yes(ok):
        return ("yes" if ok else "no") if full else f"- ({size} points, {args.views} views)"

    def lib_yes(ok):  # the library rows do not depend on --points and --views
        return "yes" if ok else "no"

    rows = ["| target | measured | met |", "|---|---|---|"]
    surface, pixel = after(f"one view, {size} points with normals, surface, --mask"), after(f"one view, {size} points with normals, pixel, --mask")
    if o3d is not None and surface and pixel:
        rows.append(f"| one view, 1M points with normals: >= 100 x Open3D HPR end to end | surface {surface:.3f} s = "
                    f"{o3d / surface:.0f} x, pixel {pixel:.3f} s = {o3d / pixel:.0f} x (Open3D {o3d:.2f} s) | "
                    f"surface {yes(o3d / surface >= 100)}, pixel {yes(o3d / pixel >= 100)} |")
    bare = after(f"one view, {size} points without normals, surface, --mask")
    if o3d_normals is not None and bare:
        rows.append(f"| the same without normals: >= 20 x Open3D estimate_normals + HPR | {bare:.3f} s against "
                    f"{o3d_normals:.2f} s = {o3d_normals / bare:.1f} x | {yes(o3d_normals / bare >= 20)} |")
    for mode, limit in (("surface", 10.0), ("pixel", 4.0)):
        batch = after(f"{args.views} views, {size} points with normals, {mode}, bits masks")
        if batch is not None:
            rows.append(f"| {args.views} views x 1M points at 1024^2, {mode}, load included: <= {limit:g} s | {batch:.2f} s | "
                        f"{yes(batch <= limit)} |")
    for mode, limit in (("pixel", 1.0), ("surface", 2.0)):
        ms = lib.get(f"dragon {mode} ms")
        if ms is not None:
            rows.append(f"| the 100,250-point dragon at 1024^2, 2 threads, {mode}: <= {limit:g} ms | {ms:.3f} ms | {lib_yes(ms <= limit)} |")
    ratios = lib.get("python ratios")
    if ratios:
        worst = max(r for _, _, r in ratios)
        spread = ", ".join(f"{m} {t}t {r:.2f}" for m, t, r in ratios)
        rows.append(f"| Python `visible` within 10 % of the C++ call (compute_visible_mask) | {spread} x | {lib_yes(worst <= 1.10)} |")
    if "depth pass M points/s" in lib:
        share = lib["depth pass M points/s"] / lib["bandwidth bound M points/s"]
        rows.append(f"| the depth pass >= 50 % of `pointvis bench`'s bandwidth bound (10^7 points, pixel, 2 threads) | "
                    f"{lib['depth pass M points/s']:.0f} M points/s of {lib['bandwidth bound M points/s']:.0f} "
                    f"({lib['bandwidth GB/s']:.1f} GB/s / 24 B) = {share:.2f} | {lib_yes(share >= 0.5)} |")
    return "\n".join(rows)


def write_page(args, started, measured, targets, lib):
    import platform
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    # The command as run from the repository, with the base named rather than its local path.
    words = []
    for word in sys.argv[1:]:
        if args.base and word == args.base:
            word = "BASE"
        elif word.startswith(str(ROOT) + os.sep):
            word = os.path.relpath(word, ROOT)
        words.append(word)
    command = "bench/targets.py " + shlex.join(words)
    base_note = f" (BASE: {args.base_label or args.base}, the \"before\" columns)" if args.base else ""
    lines = ["# Issue 13's targets, measured", "",
             f"Written by `{command}`{base_note} on {started}; load average at the end {load}; "
             f"{os.cpu_count()} cores, {platform.machine()}. Whole processes are timed by wall clock and CPU "
             "(user + system) with `os.wait4`; the library rows are Google Benchmark medians; every row comes from this "
             "one run, so compare within it. docs/performance.md explains the passes and the history.", "",
             "## Whole commands", "", measured, ""]
    if targets:
        lines += ["## Targets", "", targets, ""]
    pathlib.Path(args.write).write_text("\n".join(lines))


if __name__ == "__main__":
    main()
