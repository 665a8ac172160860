#!/usr/bin/python3
"""Katz et al.'s hidden point removal (HPR), through Open3D's own implementation, on exactly the
points and cameras of a `pointvis eval -o DIR` run.

Reads DIR/points.ply and DIR/cameras.json; for every camera and every radius runs
`PointCloud.hidden_point_removal(camera_location, radius)` and writes DIR/hpr_<tag>_<view>.txt
(one 0/1 line per point, the format of `pointvis eval --operator-mask`), plus DIR/hpr.json with the
radii and timings. Radii are diameter * 10^e, the diameter being the bounding-box diagonal of the
points (as in Open3D's documentation, whose example uses radius = diameter * 100, e = 2); the tag is
"e<e>", e.g. hpr_e2.0_3.txt.

HPR ignores the image: it keeps every point on the convex hull of the flipped cloud, wherever it
projects. The masks here are ANDed with the in-view mask (the same float arithmetic as
pointvis::pixel_of), so points outside the image are not counted against it.

Run with Debian's /usr/bin/python3 (python3-open3d, python3-numpy).
"""
import argparse
import json
import multiprocessing
import os
import pathlib
import sys
import time

import numpy as np

PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def read_ply_positions(path):
    """x, y, z of the vertex element of a PLY with no list properties before it (what pointvis writes)."""
    data = pathlib.Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply") or end < 0:
        sys.exit(f"{path}: not a PLY file (expected 'ply' ... 'end_header')")
    header = data[:end].decode("ascii").splitlines()
    fmt, count, props, in_vertex = None, 0, [], False
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            if in_vertex:
                break  # the vertex element comes first in pointvis' files; stop at the next one
            in_vertex = words[1] == "vertex"
            count = int(words[2]) if in_vertex else count
        elif words[0] == "property" and in_vertex:
            if words[1] == "list":
                sys.exit(f"{path}: list property in the vertex element; expected scalars only")
            props.append((words[2], PLY_TYPES[words[1]]))
    body = data[end + len(b"end_header\n"):]
    if fmt == "ascii":
        table = np.loadtxt(body.decode("ascii").splitlines()[:count], ndmin=2)
        names = [n for n, _ in props]
        return np.stack([table[:, names.index(a)] for a in "xyz"], axis=1).astype(np.float32)
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        sys.exit(f"{path}: unknown PLY format {fmt}")
    order = "<" if fmt == "binary_little_endian" else ">"
    dtype = np.dtype([(n, order + t) for n, t in props])
    vertices = np.frombuffer(body, dtype=dtype, count=count)
    return np.stack([vertices[a] for a in "xyz"], axis=1).astype(np.float32)


def camera_eye(camera):
    m = np.array(camera["world_to_camera"], dtype=np.float64).reshape(4, 4)
    return -m[:3, :3].T @ m[:3, 3]


def in_view_mask(points, camera):
    """pointvis::pixel_of for an undistorted perspective camera, in the same float32 steps."""
    if camera.get("projection", "perspective") != "perspective" or any(camera.get("distortion", {}).values()):
        sys.exit("hpr_open3d.py: only undistorted perspective cameras are supported (HPR needs an eye point)")
    m = np.array(camera["world_to_camera"], dtype=np.float64).reshape(4, 4)
    fx, fy, cx, cy = (camera[k] for k in ("fx", "fy", "cx", "cy"))
    f = np.float32
    rows = {}
    for col in range(4):
        r0, r1, r2 = m[0, col], m[1, col], m[2, col]
        rows[col] = f(fx * r0 + cx * r2)
        rows[4 + col] = f(fy * r1 + cy * r2)
        rows[8 + col] = f(r2)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    depth = rows[8] * x + rows[9] * y + rows[10] * z + rows[11]
    a = rows[0] * x + rows[1] * y + rows[2] * z + rows[3]
    b = rows[4] * x + rows[5] * y + rows[6] * z + rows[7]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = a / depth
        v = b / depth
    return (depth > 0) & (u >= 0) & (v >= 0) & (u < f(camera["width"])) & (v < f(camera["height"]))


def parse_exponents(text):
    """'0.5:5:0.5' (start:stop:step, inclusive) or '1,2,3'."""
    if ":" in text:
        start, stop, step = (float(s) for s in text.split(":"))
        return [round(start + i * step, 6) for i in range(int(round((stop - start) / step)) + 1)]
    return [float(s) for s in text.split(",") if s]


# Set before the worker processes fork, so each inherits the cloud instead of receiving a copy.
_SHARED = {}


def _remove_hidden(task):
    """One (radius, view): runs HPR, writes the mask, returns the milliseconds HPR took."""
    tag, radius, view = task
    points, cameras, folder, pcd = (_SHARED[k] for k in ("points", "cameras", "folder", "pcd"))
    camera = cameras[view]
    start = time.perf_counter()
    _, kept = pcd.hidden_point_removal(camera_eye(camera), radius)
    ms = (time.perf_counter() - start) * 1e3
    mask = np.zeros(len(points), dtype=bool)
    mask[np.asarray(kept, dtype=np.int64)] = True
    mask &= in_view_mask(points, camera)
    path = folder / f"hpr_{tag}_{view}.txt"
    tmp = path.with_suffix(".txt.tmp")
    tmp.write_text("\n".join(np.where(mask, "1", "0")) + "\n")
    tmp.replace(path)
    return ms


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="output folder of `pointvis eval -o DIR`")
    parser.add_argument("--exponents", default="1.5:4.5:0.5",
                        help="radius = diameter * 10^e for each e; 'start:stop:step' or a list (default 1.5:4.5:0.5); "
                             "e = 2, Open3D's documented radius, is always added")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="worker processes (Open3D's HPR runs on one core); default: one per core")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args()

    import open3d as o3d  # after argparse, so --help works without it

    folder = pathlib.Path(args.dir)
    points = read_ply_positions(folder / "points.ply")
    cameras = json.loads((folder / "cameras.json").read_text())
    if isinstance(cameras, dict):
        cameras = [cameras]
    diameter = float(np.linalg.norm(points.max(axis=0).astype(np.float64) - points.min(axis=0)))
    exponents = parse_exponents(args.exponents)
    if 2.0 not in exponents:
        exponents.append(2.0)
    _SHARED.update(points=points, cameras=cameras, folder=folder,
                   pcd=o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64))))

    tags = [(f"e{e:.1f}", e, diameter * 10.0 ** e) for e in exponents]
    tasks = [(tag, radius, view) for tag, _, radius in tags for view in range(len(cameras))]
    if args.jobs > 1:
        with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
            times = pool.map(_remove_hidden, tasks, chunksize=1)
    else:
        times = [_remove_hidden(t) for t in tasks]
    radii = []
    for i, (tag, e, radius) in enumerate(tags):
        ms = times[i * len(cameras):(i + 1) * len(cameras)]
        radii.append({"tag": tag, "exponent": e, "radius": radius, "masks": f"hpr_{tag}_{{view}}.txt", "ms": ms})
        if not args.quiet:
            print(f"hpr {tag}: radius {radius:.4g}, {np.mean(ms):.1f} ms per view", flush=True)
    summary = {"open3d": o3d.__version__, "points": len(points), "diameter": diameter,
               "documented_tag": "e2.0", "radii": radii}
    tmp = folder / "hpr.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(folder / "hpr.json")


if __name__ == "__main__":
    main()
