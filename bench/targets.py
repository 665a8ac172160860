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

  bench/targets.sh build --base /path/to/old/pointvis --reps 5
"""
import argparse
import json
import math
import os
import pathlib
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


OPEN3D_SCRIPT = r"""
import sys, json, numpy as np, open3d as o3d
cloud, camera, exponent, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
pcd = o3d.io.read_point_cloud(cloud)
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
    parser.add_argument("--no-open3d", action="store_true")
    parser.add_argument("--no-normals-rows", action="store_true", help="skip the clouds without normals")
    parser.add_argument("--o3d-reps", type=int, default=3, help="runs of the Open3D script (median)")
    parser.add_argument("--o3d-exponent", type=float, default=3.5)
    parser.add_argument("--tmp", help="work folder (default: a new temporary one)")
    args = parser.parse_args()

    work = pathlib.Path(args.tmp or tempfile.mkdtemp(prefix="pointvis-targets-"))
    work.mkdir(parents=True, exist_ok=True)
    cloud, bare = work / "cloud.ply", work / "bare.ply"
    subprocess.run([args.pointvis, "sample", args.mesh, "-n", str(args.points), "-o", str(cloud), "--seed", "1", "-q"], check=True)
    lo, hi = ply_positions_bounds(cloud, strip_to=bare)
    one, ring = cameras(lo, hi, args.views)
    (work / "cam.json").write_text(json.dumps(one))
    (work / "cams.json").write_text(json.dumps(ring))

    binaries = [("after", args.pointvis)] + ([("before", args.base)] if args.base else [])
    rows = []  # (label, command template, reps)
    for mode in ("surface", "pixel"):
        rows.append((f"one view, 1M points with normals, {mode}, --mask",
                     ["visible", str(cloud), "--camera", str(work / "cam.json"), "--mask", str(work / "m.txt"), "--mode", mode, "-q"],
                     args.reps))
    rows.append(("one view, 1M points with normals, surface, -o OUT.ply",
                 ["visible", str(cloud), "--camera", str(work / "cam.json"), "-o", str(work / "out.ply"), "-q"], args.reps))
    if not args.no_normals_rows and bare.exists():
        rows.append(("one view, 1M points without normals, surface, --mask",
                     ["visible", str(bare), "--camera", str(work / "cam.json"), "--mask", str(work / "m.txt"), "-q"], 1))
    for mode in ("surface", "pixel"):
        rows.append((f"{args.views} views, 1M points with normals, {mode}, bits masks",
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
    if not args.no_open3d:
        script = work / "hpr.py"
        script.write_text(OPEN3D_SCRIPT)
        for r in range(args.o3d_reps):
            print(f"Open3D HPR {r + 1}", file=sys.stderr, flush=True)
            results.setdefault(("Open3D HPR", "o3d"), []).append(
                timed(["/usr/bin/python3", str(script), str(cloud), str(work / "cam.json"), str(args.o3d_exponent),
                       str(work / "hpr.txt")]))

    def med(key, k):
        return statistics.median(t[k] for t in results[key])

    print("| command | " + " | ".join(f"{n} wall s | {n} cpu s" for n, _ in binaries) +
          (" | before / after (wall) |" if args.base else " |") + (" x Open3D HPR (wall) |" if not args.no_open3d else ""))
    print("|---|" + "---:|" * (2 * len(binaries)) + ("---:|" if args.base else "") + ("---:|" if not args.no_open3d else ""))
    o3d = med(("Open3D HPR", "o3d"), 0) if not args.no_open3d else None
    for label, _, reps in rows:
        cells = [f"{med((label, n), 0):.3f} | {med((label, n), 1):.3f}" for n, _ in binaries]
        line = f"| {label} ({reps} runs) | " + " | ".join(cells)
        if args.base:
            line += f" | {med((label, 'before'), 0) / med((label, 'after'), 0):.2f}"
        if o3d is not None:
            line += f" | {o3d / med((label, 'after'), 0):.1f}" if "one view" in label else " | -"
        print(line + " |")
    if o3d is not None:
        print(f"| Open3D 0.16 read_point_cloud + hidden_point_removal (d x 10^{args.o3d_exponent:g}) + mask, same file "
              f"({len(results[('Open3D HPR', 'o3d')])} runs) | {o3d:.3f} | {med(('Open3D HPR', 'o3d'), 1):.3f} |" +
              " - | - |" * (len(binaries) - 1) + (" - |" if args.base else "") + " 1 |")
    print(f"\nwork folder: {work}", file=sys.stderr)


if __name__ == "__main__":
    main()
