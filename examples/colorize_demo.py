#!/usr/bin/python3
"""End to end: a grey scan in LAS and a COLMAP reconstruction -> a coloured scan, with one command
(`pointvis colorize`) and from Python (`pointvis.colorize_colmap`), on the repository's own data.

  PYTHONPATH=build/python /usr/bin/python3 examples/colorize_demo.py --out /tmp/demo

1. A coloured scene: Spot (data/spot.ply, sampled with `pointvis sample`, coloured by height bands
   since the file has no vertex colours) standing in front of a wall of points with vertical
   stripes, so that part of the wall is hidden behind Spot from every camera.
2. Photos of it from known cameras (pointvis.render, flat colours), written as PNG
   (pointvis.write_image), with a COLMAP text model (colmap_text.py: cameras.txt PINHOLE,
   images.txt world-to-camera poses) beside them.
3. The grey scan: the same points without colours and without normals, as LAS 1.2 point format 0
   (the Python module writes only PLY/XYZ, so the script encodes the LAS itself).
4. The scan coloured back by the CLI and by the Python call, each scored against the true colours,
   and the wall points that Spot hides from every camera (a ray test against Spot's triangles)
   checked for Spot's colours.
5. The commands, ready to paste. Exit status 1 when an error exceeds the thresholds below.

Needs only numpy, the built module (build/python) and CLI (build/cli/pointvis), data/ and
colmap_text.py beside this script.
"""
import argparse
import os
import shlex
import subprocess
import sys
import time

import numpy as np

import pointvis
from colmap_text import write_colmap_model  # beside this script

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Spot's palette (warm) and the wall's (cool), far apart so a colour says where it came from.
SPOT_PALETTE = np.array([[210, 40, 40], [240, 150, 30], [235, 215, 60]], dtype=np.uint8)   # red, orange, yellow
WALL_PALETTE = np.array([[40, 80, 200], [40, 170, 90], [70, 70, 70]], dtype=np.uint8)      # blue, green, dark grey
SPOT_BAND = 0.2        # height of one colour band on Spot (world units)
WALL_STRIPE = 0.3      # width of one vertical stripe on the wall
WALL_Z = -1.5          # the wall is the plane z = WALL_Z, normals +z (toward the cameras)
WALL_SPACING = 0.015
WALL_X = (-4.5, 4.5)   # extent of the wall, so that it fills every photo
WALL_Y = (-3.4, 3.2)
SPOT_SAMPLES = 80000
W, H, FOV = 480, 360, 40.0
SPLAT = 3
TARGET = (0.0, 0.1, -0.4)
EYES = [(-1.6, 0.5, 3.6), (-0.6, 1.1, 3.8), (0.0, 0.2, 3.4), (0.7, -0.3, 3.7), (1.6, 0.6, 3.5)]

# Thresholds (per colouring run) for the exit status.
MAX_MEAN_ABS_ERROR = 8.0      # 8-bit levels, over coloured points and channels
MIN_WITHIN_20 = 0.90          # fraction of coloured points with every channel within 20 levels
MIN_COLOURED = 0.95           # fraction of the wall points some camera sees (ray test) that are coloured
MAX_SPOT_HIDDEN_COLOURED = 0.02   # Spot points no camera sees (z-buffer), as a fraction of coloured Spot points
MAX_SPOT_ON_HIDDEN_WALL = 0   # wall points hidden from every camera that got Spot's colours


# ---- a small file format ----------------------------------------------------------------------------
PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
             "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply_binary(path):
    """Minimal binary little-endian PLY reader: {element: structured array}; list properties only
    as the last property of an element with a constant count (triangle faces)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    lines = data[:end].decode("ascii").splitlines()
    assert lines[0] == "ply" and lines[1].startswith("format binary_little_endian"), path
    elements = []
    for line in lines:
        w = line.split()
        if w and w[0] == "element":
            elements.append([w[1], int(w[2]), []])
        elif w and w[0] == "property":
            elements[-1][2].append(w[1:])
    out, pos = {}, end
    for name, count, props in elements:
        if props and props[-1][0] == "list":
            _, ctype, itype, pname = props[-1]
            n = data[pos + sum(np.dtype("<" + PLY_TYPES[p[0]]).itemsize for p in props[:-1])]
            fields = [(p[1], "<" + PLY_TYPES[p[0]]) for p in props[:-1]] + [
                ("count", "<" + PLY_TYPES[ctype]), (pname, "<" + PLY_TYPES[itype], (int(n),))]
        else:
            fields = [(p[1], "<" + PLY_TYPES[p[0]]) for p in props]
        dt = np.dtype(fields)
        arr = np.frombuffer(data, dtype=dt, count=count, offset=pos)
        if "count" in dt.names:
            assert np.all(arr["count"] == arr["count"][0]), f"{path}: faces of mixed sizes"
        out[name] = arr
        pos += dt.itemsize * count
    return out


# ---- the scene ---------------------------------------------------------------------------------------
def run(cmd, log):
    log.append(" ".join(shlex.quote(c) for c in cmd))
    print("$", log[-1], flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    for line in (r.stdout + r.stderr).strip().splitlines():
        print("  " + line)
    if r.returncode != 0:
        sys.exit(f"command failed with exit status {r.returncode}")


def rotate_y90(v):
    """Spot's long axis is z; turn it side-on to the cameras (x' = z, z' = -x)."""
    v = np.asarray(v, dtype=np.float64)
    return np.stack([v[:, 2], v[:, 1], -v[:, 0]], axis=1)


def wall_grid():
    """Columns (x) and rows (y) of the wall's grid."""
    return (int(round((WALL_X[1] - WALL_X[0]) / WALL_SPACING)) + 1, int(round((WALL_Y[1] - WALL_Y[0]) / WALL_SPACING)) + 1)


def wall_points():
    xs = WALL_X[0] + np.arange(wall_grid()[0]) * WALL_SPACING
    ys = WALL_Y[0] + np.arange(wall_grid()[1]) * WALL_SPACING
    gx, gy = np.meshgrid(xs, ys)
    p = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, WALL_Z)], axis=1)
    n = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    c = WALL_PALETTE[np.floor(p[:, 0] / WALL_STRIPE).astype(int) % len(WALL_PALETTE)]
    return p, n, c


def hidden_by_mesh(points_on_wall, eye, tri):
    """Whether the segment from each wall point to `eye` passes through one of the triangles
    (all between the eye and the wall plane): the point lies in the triangle's central
    projection from the eye onto the wall plane. Exact up to the 2D point-in-triangle test."""
    e = np.asarray(eye, dtype=np.float64)
    s = (WALL_Z - e[2]) / (tri[..., 2] - e[2])                    # ray eye -> vertex meets z = WALL_Z
    shadow = e[:2] + s[..., None] * (tri[..., :2] - e[:2])        # T x 3 x 2
    lo, hi = shadow.min(axis=1), shadow.max(axis=1)
    x0, y0 = WALL_X[0], WALL_Y[0]
    nx, ny = wall_grid()
    i0 = np.floor((lo - [x0, y0]) / WALL_SPACING).astype(int)
    i1 = np.ceil((hi - [x0, y0]) / WALL_SPACING).astype(int)
    k = int((i1 - i0).max()) + 1
    off = np.arange(k)
    gi = i0[:, 0, None, None] + off[None, :, None]                # T x k x 1
    gj = i0[:, 1, None, None] + off[None, None, :]                # T x 1 x k
    gi, gj = np.broadcast_arrays(gi, gj)
    px, py = x0 + gi * WALL_SPACING, y0 + gj * WALL_SPACING
    a, b, c = shadow[:, 0], shadow[:, 1], shadow[:, 2]

    def edge(p0, p1):
        return ((p1[:, 0] - p0[:, 0])[:, None, None] * (py - p0[:, 1, None, None]) -
                (p1[:, 1] - p0[:, 1])[:, None, None] * (px - p0[:, 0, None, None]))

    e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
    inside = ((e0 >= 0) & (e1 >= 0) & (e2 >= 0)) | ((e0 <= 0) & (e1 <= 0) & (e2 <= 0))
    inside &= (gi >= 0) & (gi < nx) & (gj >= 0) & (gj < ny)
    hit = np.zeros(nx * ny, dtype=bool)
    hit[(gj[inside] * nx + gi[inside])] = True                    # meshgrid order: row j (y), column i (x)
    assert hit.size == len(points_on_wall)
    return hit


def zbuffer(cam, tri, ss=2):
    """Depth of the nearest of the triangles `tri` (T x 3 x 3, world) per pixel of `cam`, at `ss`
    samples per pixel side (pixel centres; inf where no triangle covers one)."""
    m=cam.world_to_camera; W,H=cam.width*ss,cam.height*ss
    pc=tri@m[:3,:3].T+m[:3,3]
    u=(cam.fx*pc[...,0]/pc[...,2]+cam.cx)*ss; v=(cam.fy*pc[...,1]/pc[...,2]+cam.cy)*ss; z=pc[...,2]
    lo=np.floor(np.minimum(np.minimum(u[:,0],u[:,1]),u[:,2])).astype(int); hi=np.ceil(u.max(1)).astype(int)
    lov=np.floor(v.min(1)).astype(int); hiv=np.ceil(v.max(1)).astype(int)
    k=int(max((hi-lo).max(),(hiv-lov).max()))+1; off=np.arange(k)
    gi=lo[:,None,None]+off[None,:,None]; gj=lov[:,None,None]+off[None,None,:]
    gi,gj=np.broadcast_arrays(gi,gj); px=gi+0.5; py=gj+0.5
    x0,y0,x1,y1,x2,y2=[a[:,None,None] for a in (u[:,0],v[:,0],u[:,1],v[:,1],u[:,2],v[:,2])]
    den=(y1-y2)*(x0-x2)+(x2-x1)*(y0-y2)
    with np.errstate(divide='ignore',invalid='ignore'):
        l0=((y1-y2)*(px-x2)+(x2-x1)*(py-y2))/den; l1=((y2-y0)*(px-x2)+(x0-x2)*(py-y2))/den
    l2=1-l0-l1
    ins=(l0>=0)&(l1>=0)&(l2>=0)&(gi>=0)&(gi<W)&(gj>=0)&(gj<H)
    zz=(l0*z[:,0,None,None]+l1*z[:,1,None,None]+l2*z[:,2,None,None])
    zb=np.full(W*H,np.inf); np.minimum.at(zb,(gj*W+gi)[ins],zz[ins]); return zb.reshape(H,W)
def seen_by_mesh(cam, zb, p, ss=2, tol=0.03):
    """Points `p` (on the mesh) in the frame of `cam` and within `tol` of the mesh's nearest depth."""
    m=cam.world_to_camera; pc=p@m[:3,:3].T+m[:3,3]
    u=np.floor((cam.fx*pc[:,0]/pc[:,2]+cam.cx)*ss).astype(int); v=np.floor((cam.fy*pc[:,1]/pc[:,2]+cam.cy)*ss).astype(int)
    ok=(u>=0)&(u<zb.shape[1])&(v>=0)&(v<zb.shape[0])
    r=np.zeros(len(p),bool); r[ok]=pc[ok,2]<=zb[v[ok],u[ok]]+tol; return r


# ---- scoring -----------------------------------------------------------------------------------------
def score(label, colors, coloured, truth, is_wall, hidden_all, spot_hidden, seen_wall):
    n = len(truth)
    diff = np.abs(colors.astype(int) - truth.astype(int))
    mae = float(diff[coloured].mean()) if coloured.any() else float("inf")
    within = float((diff[coloured].max(axis=1) <= 20).mean()) if coloured.any() else 0.0
    palette = np.concatenate([SPOT_PALETTE, WALL_PALETTE]).astype(int)
    nearest = np.argmin(((colors.astype(int)[:, None, :] - palette[None]) ** 2).sum(axis=2), axis=1)
    spotlike = nearest < len(SPOT_PALETTE)
    hidden_coloured = hidden_all & coloured
    spot_on_hidden = int((hidden_coloured & spotlike).sum())
    wall_spotlike = int((is_wall & coloured & spotlike).sum())
    wall_err = float(diff[is_wall & coloured].mean())
    spot_err = float(diff[~is_wall & coloured].mean())
    print(f"{label}:")
    print(f"  points coloured               {int(coloured.sum())} of {n} ({coloured.mean():.1%})"
          f"  [wall {int((is_wall & coloured).sum())}, Spot {int((~is_wall & coloured).sum())}]")
    print(f"  mean abs colour error         {mae:.2f} levels over coloured points"
          f"  [wall {wall_err:.2f}, Spot {spot_err:.2f}]")
    print(f"  within 20 levels              {within:.1%} of coloured points")
    print(f"  wall hidden from every camera {int(hidden_all.sum())} points: {int(hidden_coloured.sum())} coloured, "
          f"{spot_on_hidden} with Spot's colours")
    print(f"  (all coloured wall points nearest a Spot colour: {wall_spotlike})")
    spot_bad = int((spot_hidden & coloured).sum())
    spot_bad_frac = spot_bad / max(1, int((~is_wall & coloured).sum()))
    print(f"  Spot hidden from every camera {int(spot_hidden.sum())} points: {spot_bad} coloured "
          f"({spot_bad_frac:.1%} of coloured Spot points), mean abs error on them "
          f"{float(diff[spot_hidden & coloured].mean()) if spot_bad else 0.0:.1f}")
    if spot_bad_frac > MAX_SPOT_HIDDEN_COLOURED:
        failures_extra = [f"{label}: {spot_bad} Spot points hidden from every camera coloured "
                          f"({spot_bad_frac:.1%} > {MAX_SPOT_HIDDEN_COLOURED:.0%} of coloured Spot points)"]
    else:
        failures_extra = []
    failures = []
    if mae > MAX_MEAN_ABS_ERROR:
        failures.append(f"{label}: mean abs error {mae:.2f} > {MAX_MEAN_ABS_ERROR}")
    if within < MIN_WITHIN_20:
        failures.append(f"{label}: within 20 levels {within:.3f} < {MIN_WITHIN_20}")
    cover = float(coloured[seen_wall].mean())
    print(f"  wall seen by a camera         {int(seen_wall.sum())} points (in a frame, 2 px from its border, not behind "
          f"Spot in it): {cover:.1%} coloured")
    if cover < MIN_COLOURED:
        failures.append(f"{label}: seen wall coloured {cover:.3f} < {MIN_COLOURED}")
    if spot_on_hidden > MAX_SPOT_ON_HIDDEN_WALL:
        failures.append(f"{label}: {spot_on_hidden} hidden wall points got Spot's colours")
    return failures + failures_extra


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--cli", default=os.path.join(REPO, "build", "cli", "pointvis"), help="the pointvis CLI")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    project = os.path.join(out, "project")
    images = os.path.join(project, "images")
    model = os.path.join(project, "sparse", "0")
    os.makedirs(images, exist_ok=True)
    os.makedirs(model, exist_ok=True)
    log, failures = [], []
    t_start = time.time()
    print(f"pointvis {pointvis.__version__}, CLI {args.cli}, output in {out}\n")

    # 1. The coloured scene.
    spot_ply = os.path.join(REPO, "data", "spot.ply")
    spot_file = pointvis.read(spot_ply)
    print(f"data/spot.ply: {len(spot_file['positions'])} vertices, vertex colours: "
          f"{'yes' if spot_file['colors'] is not None else 'none, so Spot is coloured by height bands'}")
    samples = os.path.join(out, "spot_points.ply")
    run([args.cli, "sample", spot_ply, "-o", samples, "-n", str(SPOT_SAMPLES), "--seed", "7"], log)
    spot = pointvis.read(samples)
    spot_p, spot_n = rotate_y90(spot["positions"]), rotate_y90(spot["normals"])
    # Height bands, shifted by one colour on the far side (z < 0), so a far-side point painted from
    # the near side shows as an error.
    band = np.floor((spot_p[:, 1] + 1.0) / SPOT_BAND).astype(int) + (spot_p[:, 2] < 0)
    spot_c = SPOT_PALETTE[band % len(SPOT_PALETTE)]
    wall_p, wall_n, wall_c = wall_points()
    positions = np.concatenate([wall_p, spot_p]).astype(np.float32)
    normals = np.concatenate([wall_n, spot_n]).astype(np.float32)
    truth = np.concatenate([wall_c, spot_c]).astype(np.uint8)
    is_wall = np.zeros(len(positions), dtype=bool)
    is_wall[: len(wall_p)] = True
    pointvis.write(os.path.join(out, "truth.ply"), positions, normals=normals, colors=truth)
    print(f"scene: {len(wall_p)} wall points (z = {WALL_Z}, stripes {WALL_STRIPE} wide, spacing {WALL_SPACING}) + "
          f"{len(spot_p)} Spot points (side-on, bands {SPOT_BAND} high); true colours in truth.ply")

    # Which wall points Spot hides from every camera: a ray test against Spot's triangles.
    mesh = read_ply_binary(spot_ply)
    verts = rotate_y90(np.stack([mesh["vertex"][a] for a in "xyz"], axis=1))
    tri = verts[mesh["face"]["vertex_indices"].astype(np.int64)]      # T x 3 x 3
    hidden_each = np.array([hidden_by_mesh(wall_p, e, tri) for e in EYES])
    hidden_all = np.zeros(len(positions), dtype=bool)
    hidden_all[: len(wall_p)] = hidden_each.all(axis=0)
    cams = [pointvis.Camera(width=W, height=H, eye=list(e), target=list(TARGET), up=[0, 1, 0], fov_y_deg=FOV)
            for e in EYES]
    seen_wall = np.zeros(len(positions), dtype=bool)
    for cam, hid in zip(cams, hidden_each):
        m = cam.world_to_camera
        pc = wall_p @ m[:3, :3].T + m[:3, 3]
        u, v = cam.fx * pc[:, 0] / pc[:, 2] + cam.cx, cam.fy * pc[:, 1] / pc[:, 2] + cam.cy
        in_frame = (pc[:, 2] > 0) & (u >= 2) & (u <= W - 2) & (v >= 2) & (v <= H - 2)
        seen_wall[: len(wall_p)] |= in_frame & ~hid
    spot_seen = np.zeros(len(spot_p), dtype=bool)
    for cam in cams:
        spot_seen |= seen_by_mesh(cam, zbuffer(cam, tri), spot_p)
    spot_hidden = np.zeros(len(positions), dtype=bool)
    spot_hidden[len(wall_p):] = ~spot_seen
    print(f"Spot points no camera sees (Spot's triangles z-buffered per camera, 2x2 samples a pixel, depth tolerance "
          f"0.03): {int((~spot_seen).sum())} of {len(spot_p)}")
    print(f"ray test against Spot's {len(tri)} triangles: per camera {', '.join(str(int(h.sum())) for h in hidden_each)} "
          f"wall points hidden; {int(hidden_all.sum())} hidden from all {len(EYES)}")

    # 2. Photos and the COLMAP model.
    names = [f"photo_{i + 1}.png" for i in range(len(cams))]
    for cam, name in zip(cams, names):
        photo = pointvis.render(positions, cam, normals=normals, colors=truth, splat=SPLAT, shading=False,
                                background=(255, 255, 255))
        white = np.all(photo == 255, axis=2).mean()
        assert white < 0.001, f"{name}: {white:.1%} background pixels; the wall should fill the frame"
        pointvis.write_image(os.path.join(images, name), photo)
    write_colmap_model(model, cams, names)
    back = pointvis.read_colmap(project)
    pose_err = max(float(np.abs(b["camera"].world_to_camera - c.world_to_camera).max()) for b, c in zip(back, cams))
    assert pose_err < 1e-9 and [b["name"] for b in back] == names, pose_err
    print(f"{len(cams)} photos {W}x{H} (render, shading off, splat {SPLAT}) in {images}; COLMAP text model in {model} "
          f"(read back by pointvis.read_colmap: poses equal to {pose_err:.1e})")

    # 3. The grey scan: positions only (LAS point format 0 has neither colours nor normals).
    scan = os.path.join(out, "scan.las")
    pointvis.write(scan, positions)  # LAS 1.2 by extension, no colours, no normals
    scan_back = pointvis.read(scan)
    drift = float(np.abs(scan_back["positions"].astype(np.float64) - positions).max())
    assert len(scan_back["positions"]) == len(positions) and drift < 1e-4, drift
    assert scan_back["colors"] is None and scan_back["normals"] is None
    print(f"grey scan: {scan} (LAS 1.2, point format 0, scale chosen by pointvis.write; read back: {len(positions)} points, "
          f"max position difference {drift:.1e}, no colours, no normals)\n")

    # 4a. The one command.
    cli_out = os.path.join(out, "coloured_cli.ply")
    t0 = time.time()
    run([args.cli, "colorize", scan, "--colmap", project, "--images", images, "-o", cli_out], log)
    cli_ms = (time.time() - t0) * 1000
    ply = read_ply_binary(cli_out)["vertex"]
    cli_colors = np.stack([ply["red"], ply["green"], ply["blue"]], axis=1)
    cli_coloured = ply["views"] > 0
    print(f"  ({cli_ms:.0f} ms wall clock)")
    failures += score("CLI pointvis colorize", cli_colors, cli_coloured, truth, is_wall, hidden_all,
                      spot_hidden, seen_wall)

    # 4b. The same from Python.
    py_snippet = (f"scan = pointvis.read({scan!r})\n"
                  f"result = pointvis.colorize_colmap(scan['positions'], {project!r}, {images!r})\n"
                  f"pointvis.write({os.path.join(out, 'coloured_py.ply')!r}, scan['positions'], colors=result['colors'])")
    print("\n>>> " + py_snippet.replace("\n", "\n>>> "))
    t0 = time.time()
    s = pointvis.read(scan)
    result = pointvis.colorize_colmap(s["positions"], project, images)
    pointvis.write(os.path.join(out, "coloured_py.ply"), s["positions"], colors=result["colors"])
    py_ms = (time.time() - t0) * 1000
    for v in result["per_view"]:
        print(f"  {v['name']}: {v['visible']} visible, {v['coloured']} coloured, {v['ms']:.0f} ms")
    for w in result["warnings"]:
        print(f"  warning: {w}")
    print(f"  {result['coloured_count']} of {len(positions)} points coloured ({py_ms:.0f} ms wall clock)")
    failures += score("Python pointvis.colorize_colmap (normals estimated, as the CLI does)", result["colors"],
                      result["coloured"], truth, is_wall, hidden_all,
                      spot_hidden, seen_wall)
    # For comparison (not part of the exit status): the Python call without normal estimation, as the CLI runs.
    plain = pointvis.colorize_colmap(s["positions"], project, images, estimate_normals=False)
    score("Python pointvis.colorize_colmap(..., estimate_normals=False) [for comparison, not scored]",
          plain["colors"], plain["coloured"], truth, is_wall, hidden_all, spot_hidden, seen_wall)
    same = float((np.abs(result["colors"].astype(int) - cli_colors.astype(int)).max(axis=1) <= 1).mean())
    print(f"CLI and Python agree within 1 level on {same:.1%} of points "
          f"(both estimate normals the same way)")

    # 5. The commands, for a note.
    print("\nCommands run (paste-ready):\n```sh")
    print(f"cd {shlex.quote(REPO)}")
    for c in log:
        print(c)
    print("```\n```python\nimport pointvis   # PYTHONPATH=build/python /usr/bin/python3\n" + py_snippet + "\n```")
    print(f"\nfiles: {out}/{{truth.ply, scan.las, coloured_cli.ply, coloured_py.ply, project/images/photo_*.png, "
          f"project/sparse/0/{{cameras,images}}.txt}}  ({time.time() - t_start:.1f} s in all)")
    if failures:
        print("\nFAILED:\n  " + "\n  ".join(failures))
        return 1
    print(f"\nOK: mean abs error <= {MAX_MEAN_ABS_ERROR}, within-20 >= {MIN_WITHIN_20:.0%}, coloured >= "
          f"{MIN_COLOURED:.0%}, no hidden wall point with Spot's colours, for both runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
