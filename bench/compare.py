#!/usr/bin/python3
"""One run, same points, same camera: pointvis' fast visibility against Open3D's hidden point removal.

For each point count (100k and 1M; --quick: 100k only) it samples points on the mesh with
`pointvis sample` (area-uniform, face normals), reads them with pointvis.read, frames the model
with one camera (eye = centre + 2.5 x radius along a fixed direction, looking at the centre,
fov 40, 1024 x 1024) and times, as the median of several repetitions after one warm-up call
(time.perf_counter around the call alone):

  - pointvis.visible(mode="surface") with threads=1 and threads=2 (our pipeline), with the point
    spacing estimated on every call (the default) and given (estimate_point_spacing once, untimed);
  - pointvis.visible(mode="pixel") with threads=1 and threads=2, which is the paper's exact
    configuration (all three stages, one point per pixel, k = 20): the same call;
  - the same pixel-mode mask through compute_visibility, the reference path visible() took before
    the fast path (pointvis._visible_reference, one thread);
  - both modes again, threads=2, on the cloud in pointvis.spatial_order (reordered once, untimed);
  - Open3D's PointCloud.hidden_point_removal(eye, radius) at its documented radius
    (diameter x 100) and at the best radius of docs/accuracy.md for the dragon
    (diameter x 10^3.5), diameter = bounding-box diagonal; qhull, one thread.

The given (face) normals are passed to pointvis, so no normal estimation is timed. F1 is against
ray-cast ground truth from `pointvis eval --camera ... --write-labels` on the same points (eval
samples with the same seed as `pointvis sample`; the script checks the files are identical).
HPR masks are ANDed with the in-image mask, as in bench/accuracy (HPR ignores the image frame).

Prints a Markdown table and writes it as JSON to --out. Also prints the machine's memory read
bandwidth (numpy sum over 512 MB, one thread, best of 5) and the lower bound it implies for a
depth pass that reads 24 bytes per point. Builds nothing: run through bench/compare.sh.
"""
import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "accuracy"))
from hpr_open3d import in_view_mask  # noqa: E402  (bench/accuracy: the same in-image test as the accuracy table)

import pointvis  # noqa: E402  (PYTHONPATH=<build>/python, set by compare.sh)

PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
             "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply_vertex_property(path, name):
    """One scalar property of the vertex element of a binary little-endian PLY as pointvis writes it."""
    data = pathlib.Path(path).read_bytes()
    end = data.find(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise SystemExit(f"{path}: expected a binary little-endian PLY")
    props, count, in_vertex = [], 0, False
    for line in header:
        w = line.split()
        if w and w[0] == "element":
            if in_vertex:
                break
            in_vertex, count = w[1] == "vertex", int(w[2])
        elif w and w[0] == "property" and in_vertex:
            props.append((w[2], "<" + PLY_TYPES[w[1]]))
    vertices = np.frombuffer(data[end + len(b"end_header\n"):], dtype=np.dtype(props), count=count)
    return np.array(vertices[name])


def f1_score(mask, truth):
    tp = int(np.count_nonzero(mask & truth))
    fp = int(np.count_nonzero(mask & ~truth))
    fn = int(np.count_nonzero(~mask & truth))
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    return 2 * precision * recall / (precision + recall) if precision + recall else 0.0


def median_ms(call, reps):
    """Warm-up call (its result is returned), then the median of `reps` timed calls, in ms."""
    result = call()
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        call()
        times.append((time.perf_counter() - start) * 1e3)
    return result, statistics.median(times), times


def read_bandwidth(megabytes=512, tries=5):
    a = np.ones(megabytes * (1 << 20) // 8, dtype=np.float64)
    a.sum()
    best = float("inf")
    for _ in range(tries):
        start = time.perf_counter()
        a.sum()
        best = min(best, time.perf_counter() - start)
    return a.nbytes / best


def framing_camera(points, size, fov):
    lo, hi = points.min(axis=0).astype(np.float64), points.max(axis=0).astype(np.float64)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo)) / 2
    direction = np.array([0.35, 0.25, 1.0])
    direction /= np.linalg.norm(direction)
    eye = centre + 2.5 * radius * direction
    keys = dict(width=size[0], height=size[1], eye=eye.tolist(), target=centre.tolist(), up=[0, 1, 0], fov_y_deg=fov)
    return keys, float(np.linalg.norm(hi - lo))


def run(cmd):
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))}: exit {done.returncode}\n{done.stderr}")
    return done


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pointvis", default=str(ROOT / "build" / "cli" / "pointvis"), help="the built CLI")
    parser.add_argument("--mesh", default=str(ROOT / "data" / "dragon_res2.ply"))
    parser.add_argument("--sizes", default="100000,1000000", help="point counts (default 100000,1000000)")
    parser.add_argument("--quick", action="store_true", help="100k points only")
    parser.add_argument("--image", default="1024x1024")
    parser.add_argument("--fov", type=float, default=40.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--reps", type=int, default=7, help="timed repetitions of pointvis calls (default 7)")
    parser.add_argument("--o3d-reps", type=int, default=3, help="timed repetitions of Open3D calls (default 3)")
    parser.add_argument("--best-exponent", type=float, default=3.5,
                        help="HPR best radius = diameter x 10^e (docs/accuracy.md, dragon cases: 3.5)")
    parser.add_argument("--no-open3d", action="store_true", help="skip Open3D")
    parser.add_argument("--no-f1", action="store_true", help="skip ground truth (pointvis eval)")
    parser.add_argument("--tmp", help="work folder (default: a new temporary one)")
    parser.add_argument("--out", help="write the table as JSON here")
    args = parser.parse_args()

    sizes = [100000] if args.quick else [int(s) for s in args.sizes.split(",") if s]
    width, height = (int(v) for v in args.image.lower().split("x"))
    work = pathlib.Path(args.tmp or tempfile.mkdtemp(prefix="pointvis-compare-"))
    work.mkdir(parents=True, exist_ok=True)
    o3d = None
    if not args.no_open3d:
        import open3d as o3d

    bandwidth = read_bandwidth()
    rows, notes = [], []
    for n in sizes:
        ply = work / f"points_{n}.ply"
        run([args.pointvis, "sample", args.mesh, "-o", str(ply), "-n", str(n), "--seed", str(args.seed), "-q"])
        cloud = pointvis.read(str(ply))
        points, normals = cloud["positions"], cloud["normals"]
        keys, diameter = framing_camera(points, (width, height), args.fov)
        cam = pointvis.Camera(**keys)
        camera_file = work / f"camera_{n}.json"
        camera_file.write_text(json.dumps(keys))

        truth = None
        if not args.no_f1:
            folder = work / f"eval_{n}"
            run([args.pointvis, "eval", args.mesh, "-n", str(n), "--seed", str(args.seed), "--camera", str(camera_file),
                 "--views", "0", "--close-ups", "0", "-o", str(folder), "--no-images", "--write-labels", "-q"])
            if np.array_equal(pointvis.read(str(folder / "points.ply"))["positions"], points):
                truth = read_ply_vertex_property(folder / "labels_0.ply", "visible") != 0
                evaluated = json.loads((folder / "eval.json").read_text())["summary"]
            else:
                notes.append(f"n={n}: eval's points differ from `pointvis sample`'s; F1 skipped")

        order = pointvis.spatial_order(points)
        inverse = np.empty_like(order)
        inverse[order] = np.arange(len(order), dtype=order.dtype)
        ordered_points, ordered_normals = np.ascontiguousarray(points[order]), np.ascontiguousarray(normals[order])

        # A property of the cloud, like its normals: computed once, untimed, for the "spacing given" rows.
        spacing = pointvis.estimate_point_spacing(points)
        ops = []
        for mode, label, given in (("surface", "pointvis surface (ours)", 0.0),
                                   ("surface", "pointvis surface (ours), spacing given", spacing),
                                   ("pixel", "pointvis pixel = paper exact (k=20, all stages)", 0.0)):
            for threads in (1, 2):
                ops.append((label, threads, lambda m=mode, t=threads, g=given: pointvis.visible(
                    points, cam, normals=normals, mode=m, k=20.0, threads=t, point_spacing=g), args.reps, None))
        ops.append(("paper exact via compute_visibility (reference path)", 1,
                    lambda: pointvis._visible_reference(points, cam, normals=normals, mode="pixel", k=20.0), args.reps, None))
        for mode, label in (("surface", "pointvis surface, spacing given, spatial_order cloud"),
                            ("pixel", "pointvis pixel, spatial_order cloud")):
            ops.append((label, 2, lambda m=mode: pointvis.visible(
                ordered_points, cam, normals=ordered_normals, mode=m, k=20.0, threads=2, point_spacing=spacing),
                args.reps,
                lambda mask: mask[inverse]))  # back to the original point order, for F1
        if o3d is not None:
            pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
            in_view = in_view_mask(points, json.loads(cam.to_json()))
            eye = np.asarray(cam.eye, dtype=np.float64)

            def hpr_mask(result):
                mask = np.zeros(len(points), dtype=bool)
                mask[np.asarray(result[1], dtype=np.int64)] = True
                return mask & in_view

            # Timed: the Open3D call alone; the mask is built from the warm-up call's result.
            ops.append(("Open3D HPR, documented radius (d x 100)", "1 (qhull)",
                        lambda: pcd.hidden_point_removal(eye, diameter * 100.0), args.o3d_reps, hpr_mask))
            ops.append((f"Open3D HPR, best radius (d x 10^{args.best_exponent:g})", "1 (qhull)",
                        lambda: pcd.hidden_point_removal(eye, diameter * 10.0 ** args.best_exponent),
                        args.o3d_reps, hpr_mask))

        size_rows = []
        for label, threads, call, reps, to_mask in ops:
            print(f"n={n}: {label}, threads {threads} ...", file=sys.stderr, flush=True)
            result, ms, times = median_ms(call, reps)
            mask = to_mask(result) if to_mask is not None else result
            row = {"operator": label, "n": n, "threads": threads, "median_ms": ms, "times_ms": times,
                   "points_per_s": n / (ms / 1e3), "visible": int(np.count_nonzero(mask))}
            if truth is not None:
                row["f1"] = f1_score(np.asarray(mask, dtype=bool), truth)
            size_rows.append(row)
        hpr_best = next((r["median_ms"] for r in size_rows if r["operator"].startswith("Open3D HPR, best")), None)
        for r in size_rows:
            r["speedup_vs_hpr_best"] = hpr_best / r["median_ms"] if hpr_best else None
        if truth is not None:
            # Cross-check: our F1 of the same masks against eval's own scoring of its operators.
            ours = next(r for r in size_rows if r["operator"].startswith("pointvis surface (ours)"))
            paper = next(r for r in size_rows if r["operator"].startswith("pointvis pixel"))
            notes.append(f"n={n}: eval.json scores paper F1 {evaluated['paper']['f1']:.4f}, ours F1 "
                         f"{evaluated['ours']['f1']:.4f}; this script: {paper['f1']:.4f}, {ours['f1']:.4f}; "
                         f"{int(truth.sum())} of {n} points truly visible")
        rows += size_rows

    lines = ["| operator | n | threads | median ms | points/s | speed-up vs HPR best | F1 |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        speed = f"{r['speedup_vs_hpr_best']:.1f}x" if r["speedup_vs_hpr_best"] else "-"
        f1 = f"{r['f1']:.4f}" if "f1" in r else "-"
        lines.append(f"| {r['operator']} | {r['n']} | {r['threads']} | {r['median_ms']:.2f} | "
                     f"{r['points_per_s'] / 1e6:.1f} M | {speed} | {f1} |")
    print("\n".join(lines))
    bound_ms = {n: 24 * n / bandwidth * 1e3 for n in sizes}
    print(f"\nMemory read bandwidth {bandwidth / 1e9:.1f} GB/s (numpy sum over 512 MB, one thread, best of 5): "
          "a depth pass reading 24 bytes/point takes at least " +
          ", ".join(f"{ms:.2f} ms at n={n}" for n, ms in bound_ms.items()) + " on one thread.")
    for note in notes:
        print(note)
    print(f"Camera: {width}x{height}, fov {args.fov:g}, eye = centre + 2.5 x radius along (0.35, 0.25, 1); "
          f"pointvis medians of {args.reps}, Open3D of {args.o3d_reps}, after one warm-up; face normals given.")

    if args.out:
        summary = {"mesh": os.path.relpath(args.mesh, ROOT) if args.mesh.startswith(str(ROOT)) else args.mesh,
                   "image": [width, height], "fov_y_deg": args.fov, "seed": args.seed,
                   "pointvis": pointvis.__version__, "open3d": o3d.__version__ if o3d else None,
                   "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                               "read_bandwidth_bytes_per_s": bandwidth,
                               "depth_pass_lower_bound_ms_24_bytes_per_point": {str(n): v for n, v in bound_ms.items()}},
                   "reps": args.reps, "o3d_reps": args.o3d_reps, "notes": notes, "rows": rows}
        pathlib.Path(args.out).write_text(json.dumps(summary, indent=2) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
