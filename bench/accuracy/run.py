#!/usr/bin/python3
"""The accuracy benchmark of issue 3: every case of bench/accuracy/manifest.json through
`pointvis eval` (ray-cast ground truth; the paper's rule, ours, the paper without its window) and
Open3D's hidden point removal (bench/accuracy/hpr_open3d.py) at its documented radius and at the
best radius of a sweep, then docs/accuracy.md with all of them side by side.

    python3 bench/accuracy/run.py --pointvis build/cli/pointvis

Builds nothing: give it a built pointvis. Per case it writes OUT/<case>/ (eval.json, eval.md,
index.html with the error images, the HPR masks) and OUT/index.html linking them.
"""
import argparse
import concurrent.futures
import datetime
import hashlib
import json
import os
import pathlib
import resource
import subprocess
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PYTHON = "/usr/bin/python3"  # Debian's, with python3-open3d and python3-numpy
REGENERATE = "python3 bench/accuracy/run.py --pointvis build/cli/pointvis"


def run(cmd, quiet):
    if not quiet:
        print("  $ " + " ".join(str(c) for c in cmd), flush=True)
    result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"failed ({result.returncode}): {' '.join(str(c) for c in cmd)}\n{result.stdout}{result.stderr}")
    return result.stdout


# ---- the multi-model scene ------------------------------------------------------------------------
def build_row_scene(scene, path):
    """Models scaled to a unit bounding-box diagonal, centred in y and z, packed along x with a gap."""
    vertices, faces, x = [], [], 0.0
    for model in scene["models"]:
        v, f = read_model(model)
        width = v[:, 0].max() - v[:, 0].min()
        v[:, 0] += x + width / 2
        x += width + scene["gap"]
        faces.append(f + sum(len(a) for a in vertices))
        vertices.append(v)
    write_mesh_ply(path, np.concatenate(vertices), np.concatenate(faces), "row scene of bench/accuracy/manifest.json")


def read_model(model):
    import open3d as o3d
    mesh = o3d.io.read_triangle_mesh(str(ROOT / model))
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.triangles, dtype=np.int64)
    if len(f) == 0:
        sys.exit(f"{model}: no triangles")
    lo, hi = v.min(axis=0), v.max(axis=0)
    return (v - (lo + hi) / 2) / np.linalg.norm(hi - lo), f


def write_mesh_ply(path, v, f, comment):
    v = np.asarray(v).astype("<f4")
    header = (f"ply\nformat binary_little_endian 1.0\ncomment {comment}\n"
              f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    face_records = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face_records["n"] = 3
    face_records["i"] = f
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode("ascii") + v.tobytes() + face_records.tobytes())


def build_ground_scene(scene, path):
    """Models scaled to a unit bounding-box diagonal, standing on y = 0 in a row (gap apart, each
    turned about y by its angle), on a square floor reaching `margin` beyond them. The floor is one
    grid of triangles; the models' bottoms touch it. Returns the objects' box (lo, hi)."""
    vertices, faces, x = [], [], 0.0
    for model, angle in zip(scene["models"], scene.get("angles_deg", [0] * len(scene["models"]))):
        v, f = read_model(model)
        a = np.radians(angle)
        rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
        v = v @ rot.T
        v[:, 1] -= v[:, 1].min()
        width = v[:, 0].max() - v[:, 0].min()
        v[:, 0] += x - v[:, 0].min()
        v[:, 2] -= (v[:, 2].max() + v[:, 2].min()) / 2
        x += width + scene["gap"]
        faces.append(f + sum(len(q) for q in vertices))
        vertices.append(v)
    v = np.concatenate(vertices)
    lo, hi = v.min(axis=0), v.max(axis=0)
    center = (lo + hi) / 2
    half = max(hi[0] - lo[0], hi[2] - lo[2]) / 2 + scene["margin"]
    n = 16
    g = np.linspace(-half, half, n + 1)
    floor_v = np.array([[center[0] + a, 0.0, center[2] + b] for b in g for a in g])
    floor_f = []
    for j in range(n):
        for i in range(n):
            q = j * (n + 1) + i
            floor_f += [[q, q + n + 1, q + 1], [q + 1, q + n + 1, q + n + 2]]  # facing +y
    f = np.concatenate(faces + [np.array(floor_f) + len(v)])
    write_mesh_ply(path, np.concatenate([v, floor_v]), f, "ground scene of bench/accuracy/manifest.json")
    return lo, hi


def ground_cameras(box, views, size, fov=40.0):
    """Look-at cameras around the objects' box: per view (azimuth, elevation, distance) in degrees
    and in framing distances (1 = the objects' bounding sphere fills the field of view), looking at
    the box centre at 40 % of its height. Low elevations graze the floor."""
    lo, hi = np.asarray(box[0]), np.asarray(box[1])
    width, height = (int(t) for t in size.split("x"))
    target = np.array([(lo[0] + hi[0]) / 2, 0.4 * hi[1], (lo[2] + hi[2]) / 2])
    radius = np.linalg.norm(hi - lo) / 2
    half = np.radians(fov) / 2
    cams = []
    for az, el, dist in views:
        a, e = np.radians(az), np.radians(el)
        direction = np.array([np.cos(e) * np.cos(a), np.sin(e), np.cos(e) * np.sin(a)])
        eye = target + direction * dist * radius / np.sin(half)
        cams.append({"width": width, "height": height, "eye": eye.tolist(), "target": target.tolist(),
                     "up": [0, 1, 0], "fov_y_deg": fov})
    return cams


def prepare_scene(manifest, name, out):
    """Builds a manifest scene once per run; returns (mesh path, objects' box or None)."""
    scene = manifest["scenes"][name]
    path = out / "scenes" / f"{name}.ply"
    box_path = out / "scenes" / f"{name}.box.json"
    if not path.exists() or not box_path.exists():
        if scene.get("kind") == "ground":
            lo, hi = build_ground_scene(scene, path)
            box_path.write_text(json.dumps([lo.tolist(), hi.tolist()]))
        else:
            build_row_scene(scene, path)
            box_path.write_text("null")
    return path, json.loads(box_path.read_text())


def prepare_scan_spec(manifest, case, out, folder):
    """The --scan file of a case: a committed one (scan_file), or one written from the manifest's
    scan block over a generated scene (its views: the scene's cameras; a fused scan's trajectory:
    a ring of frames around the objects)."""
    if "scan_file" in case:
        return ROOT / "bench" / "accuracy" / case["scan_file"]
    scan = dict(case["scan"])
    mesh, box = prepare_scene(manifest, scan.pop("scene"), out)
    scan["mesh"] = str(mesh)
    if scan["kind"] == "lidar":
        views = folder / "views.json"
        views.write_text(json.dumps(ground_cameras(box, case["cameras"], case["size"]), indent=1))
        scan["views"] = str(views)
        lo, hi = np.asarray(box[0]), np.asarray(box[1])
        center = (lo + hi) / 2
        scan["stations"] = [[center[0] + dx, h, center[2] + dz] for dx, h, dz in scan["stations"]]
    elif scan["kind"] == "fused":
        ring = scan.pop("ring")
        frames = [(ring["azimuth0_deg"] + k * ring["azimuth_step_deg"], ring["elevation_deg"], ring["distance"])
                  for k in range(ring["frames"])]
        trajectory = folder / "trajectory.json"
        trajectory.write_text(json.dumps(ground_cameras(box, frames, ring["size"], ring.get("fov_y_deg", 55)), indent=1))
        scan["trajectory"] = str(trajectory)
        held = [k for k in range(ring["frames"]) if k % ring["hold_out_every"] == ring["hold_out_every"] // 2]
        scan["held_out"] = held
        scan["fuse"] = [k for k in range(ring["frames"]) if k not in held]
    spec = folder / "scan.json"
    spec.write_text(json.dumps(scan, indent=1))
    return spec


# ---- one case -----------------------------------------------------------------------------------
def eval_args(pointvis, case, model, folder, scan_spec=None, cameras=None):
    if scan_spec is not None:
        args = [pointvis, "eval", "--scan", scan_spec, "-o", folder]
    else:
        args = [pointvis, "eval", model, "-o", folder, "--seed", case["seed"]]
        if cameras is not None:
            args += ["--camera", cameras]
        else:
            args += ["--views", case["views"], "--close-ups", case["close_ups"], "--size", case["size"]]
        args += ["--vertices"] if case.get("vertices") else ["--points", case["points"]]
        if case["noise"]:
            args += ["--noise", case["noise"]]
        if case["nonuniform"]:
            args += ["--nonuniform"]
        if case["no_normals"]:
            args += ["--no-normals"]
    if case.get("outliers"):
        args += ["--outliers", case["outliers"]]
    return args


def points_digest(folder):
    return hashlib.sha256((folder / "points.ply").read_bytes()).hexdigest()


def run_case(pointvis, case, model, folder, images, quiet, scan_spec=None, cameras=None, hpr=True, reuse_hpr=False):
    start = time.time()
    base = eval_args(pointvis, case, model, folder, scan_spec, cameras)
    if not hpr:  # our operators and the in-view baseline only
        run(base + ["--quiet"] + ([] if images else ["--no-images"]), quiet)
        result = json.loads((folder / "eval.json").read_text())
        result["wall_s"] = time.time() - start
        return result
    masks = lambda tags: sum((["--operator-mask", f"hpr-{r['tag']}={folder / r['masks']}"]
                              for r in swept["radii"] if r["tag"] in tags), [])
    sweep_path = folder / "hpr_sweep.json"
    if reuse_hpr:
        # HPR's masks depend only on the points and cameras, which `pointvis eval` makes the same
        # from the case's seed: the sweep of an earlier run stands where they are byte for byte equal.
        if not sweep_path.exists() or not (folder / "hpr.json").exists():
            sys.exit(f"--reuse-hpr: {folder} holds no HPR sweep ({sweep_path.name}, hpr.json); run once without it")
        sweep = json.loads(sweep_path.read_text())
        if sweep["exponents"] != case["hpr_exponents"]:
            sys.exit(f"--reuse-hpr: {sweep_path} swept exponents {sweep['exponents']}, the manifest asks for "
                     f"{case['hpr_exponents']}; run the case without --reuse-hpr")
        swept = json.loads((folder / "hpr.json").read_text())
        best = sweep["best"]
        keep = {swept["documented_tag"], best}
        run(base + masks(keep) + ["--quiet"] + ([] if images else ["--no-images"]), quiet)
        if points_digest(folder) != sweep["points_sha256"]:
            sys.exit(f"--reuse-hpr: {folder / 'points.ply'} is not the cloud HPR was swept on (its SHA-256 "
                     "differs); run the case without --reuse-hpr")
    else:
        # 1. points.ply and cameras.json, for HPR to run on exactly the same points and cameras.
        run(base + ["--no-images", "--quiet"], quiet)
        # 2. HPR at every radius of the sweep.
        run([PYTHON, HERE / "hpr_open3d.py", folder, "--exponents", case["hpr_exponents"], "--quiet"], quiet)
        swept = json.loads((folder / "hpr.json").read_text())
        # 3. Every radius scored, to pick the best one by mean F1.
        run(base + masks({r["tag"] for r in swept["radii"]}) + ["--no-images", "--quiet"], quiet)
        scored = json.loads((folder / "eval.json").read_text())
        best = max((r["tag"] for r in swept["radii"]), key=lambda t: scored["summary"][f"hpr-{t}"]["f1"])
        sweep = {"exponents": case["hpr_exponents"], "points_sha256": points_digest(folder), "best": best,
                 "f1": {r["tag"]: scored["summary"][f"hpr-{r['tag']}"]["f1"] for r in swept["radii"]}}
        sweep_path.write_text(json.dumps(sweep, indent=1) + "\n")
        # 4. The report of the case: our operators, HPR at its documented and at its best radius.
        keep = {swept["documented_tag"], best}
        run(base + masks(keep) + ["--quiet"] + ([] if images else ["--no-images"]), quiet)
        for r in swept["radii"]:  # the other radii's masks are in the sweep's numbers; they are large
            if r["tag"] not in keep:
                for view in range(len(scored["views"])):
                    (folder / r["masks"].format(view=view)).unlink(missing_ok=True)
    result = json.loads((folder / "eval.json").read_text())
    result["hpr"] = swept
    result["hpr_best_tag"] = best
    result["hpr_sweep_f1"] = sweep["f1"]
    result["wall_s"] = time.time() - start
    return result


def summarize(case, result):
    s = result["summary"]
    views = result["views"]
    best = result["hpr_best_tag"]
    documented = result["hpr"]["documented_tag"]
    hpr_ms = {r["tag"]: float(np.mean(r["ms"])) for r in result["hpr"]["radii"]}
    f1 = lambda v, op: v["operators"][op]["f1"]
    mean = lambda key: float(np.mean([v[key] for v in views]))
    pixel = lambda op, key: float(np.mean([v["operators"][op]["pixel"][key] for v in views]))
    return {
        "name": case["name"], "split": case["split"], "points": result["points"], "size": case["size"],
        "views": len(views), "with_normals": not case["no_normals"], "noise": case["noise"],
        "outliers": case.get("outliers", 0), "kind": case_kind(case),
        "paper": s["paper"], "ours": s["ours"], "cull_depth": s["paper-cull-depth"], "in_view": s["in-view"],
        "hpr_documented": s[f"hpr-{documented}"], "hpr_best": s[f"hpr-{best}"], "best_tag": best,
        "hpr_best_exponent": float(best[1:]), "hpr_sweep_f1": result["hpr_sweep_f1"],
        "ours_at_least_hpr_views": sum(f1(v, "ours") >= f1(v, f"hpr-{best}") for v in views),
        "ours_above_in_view_views": sum(f1(v, "ours") > f1(v, "in-view") for v in views),
        "per_view": [{"ours": f1(v, "ours"), "hpr_best": f1(v, f"hpr-{best}"), "in_view": f1(v, "in-view"),
                      "paper": f1(v, "paper")} for v in views],
        "paper_pixel_precision": pixel("paper", "pixel_precision"),
        "cull_depth_pixel_precision": pixel("paper-cull-depth", "pixel_precision"),
        "recall_ceiling": mean("recall_ceiling"), "density": mean("density"),
        "ms_truth": mean("ms_ground_truth"), "ms_hpr_documented": hpr_ms[documented], "ms_hpr_best": hpr_ms[best],
        "ms_normals": result.get("ms_normal_estimate"), "wall_s": result["wall_s"],
    }


def case_kind(case):
    if "scan_file" in case:
        return "real RGB-D frames"
    if "scan" in case:
        return {"lidar": "simulated LiDAR", "fused": "simulated fused RGB-D"}[case["scan"]["kind"]]
    if "scene" in case:
        return "scene " + case["scene"]
    return pathlib.Path(case["model"]).stem


# ---- the report -----------------------------------------------------------------------------------
def f4(x):
    return f"{x:.4f}"


SPLITS = [("train", "Training cases (issue 11): the defaults were chosen on these"),
          ("held-out", "Held-out cases (issue 11): never tuned on"),
          ("issue-3", "The cases of issue 3 (clean samples of meshes; the table before issue 11)")]


def f1_table(w, rows):
    w("| case | what | points | views | in-view | paper | ours | HPR r=100d | HPR best | best r | ours min F1 | ours >= HPR best | ours > in-view |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        # The row's best operator in bold.
        scores = {op: r[op]["f1"] for op in ("in_view", "paper", "ours", "hpr_documented", "hpr_best")}
        best = max(scores.values())
        cell = {op: f"**{f4(v)}**" if v == best else f4(v) for op, v in scores.items()}
        w(f"| {r['name']} | {r['kind']}{'' if r['with_normals'] else ', no normals'} | {r['points']} | {r['views']} | "
          f"{cell['in_view']} | {cell['paper']} | {cell['ours']} | "
          f"{cell['hpr_documented']} | {cell['hpr_best']} | d x 10^{r['hpr_best_exponent']:g} | "
          f"{f4(r['ours']['min_f1'])} | {r['ours_at_least_hpr_views']}/{r['views']} | {r['ours_above_in_view_views']}/{r['views']} |")
    w("")


def targets_issue_11(w, rows):
    held = [r for r in rows if r["split"] == "held-out"]
    clean = [r for r in held if r["noise"] == 0 and r["outliers"] == 0 and "scan" not in r["kind"]
             and "RGB-D" not in r["kind"] and "LiDAR" not in r["kind"]]
    no_normals = [r for r in clean if not r["with_normals"]]
    with_normals = [r for r in clean if r["with_normals"]]
    fused = [r for r in held if "RGB-D" in r["kind"]]
    noisy = [r for r in held if abs(r["noise"] - 0.005) < 1e-9]
    outliers = [r for r in held if r["outliers"] >= 0.01]

    def verdict(ok):
        return "met" if ok else "**missed**"

    def worst(subset, key):
        return min(subset, key=lambda r: r["ours"][key])

    w("| target (held-out cases) | measured | |")
    w("|---|---|---|")
    for label, subset, mean_min, view_min in [("no normals: mean F1 >= 0.98, no view below 0.95", no_normals, 0.98, 0.95),
                                              ("with normals: mean F1 >= 0.99, no view below 0.97", with_normals, 0.99, 0.97)]:
        if subset:
            a, b = worst(subset, "f1"), worst(subset, "min_f1")
            w(f"| {label} | worst mean {f4(a['ours']['f1'])} ({a['name']}), worst view {f4(b['ours']['min_f1'])} ({b['name']}) | "
              f"{verdict(a['ours']['f1'] >= mean_min and b['ours']['min_f1'] >= view_min)} |")
    if fused:
        lost = [(r["name"], i) for r in fused for i, v in enumerate(r["per_view"])
                if not (v["ours"] > v["in_view"] and v["ours"] > v["hpr_best"])]
        w(f"| fused scans: above in-view and HPR best on every held-out view | "
          f"{len(lost)} view(s) not above both{': ' + ', '.join(f'{n} view {i}' for n, i in lost) if lost else ''}; "
          f"ours " + ", ".join(f"{r['name']} {f4(r['ours']['f1'])} (in-view {f4(r['in_view']['f1'])}, HPR {f4(r['hpr_best']['f1'])})" for r in fused)
          + f" | {verdict(not lost)} |")
    if noisy:
        a = worst(noisy, "f1")
        w(f"| 0.5 % noise: mean F1 >= 0.95 at 100k and 1M | worst {f4(a['ours']['f1'])} ({a['name']}) | {verdict(a['ours']['f1'] >= 0.95)} |")
    if outliers:
        a = worst(outliers, "f1")
        w(f"| 1 % outliers: mean F1 >= 0.97 | worst {f4(a['ours']['f1'])} ({a['name']}) | {verdict(a['ours']['f1'] >= 0.97)} |")
    lost = [r["name"] for r in rows if r["ours_at_least_hpr_views"] < r["views"]]
    w(f"| at least HPR best on every view of every case (all splits) | {len(lost)} case(s) with a view lost"
      f"{': ' + ', '.join(lost) if lost else ''} | {verdict(not lost)} |")
    w("")


def markdown(rows, manifest, total_s, cpu_s, pointvis_version, command, notes, jobs=1, reused_hpr=False):
    out = []
    w = out.append
    w("# Accuracy against ground truth\n")
    w(f"Regenerate with `{command}` from the repository root (builds nothing; this run took "
      f"{total_s:.0f} s, {cpu_s:.0f} s of CPU, {jobs} case{'s' if jobs > 1 else ''} at a time on {os.cpu_count()} cores shared with other work"
      f"{'; the HPR sweeps were those of an earlier run on the same points and cameras, --reuse-hpr' if reused_hpr else ''}). Generated "
      f"{datetime.date.today().isoformat()} by {pointvis_version}, "
      f"Open3D {rows[0]['open3d'] if rows and 'open3d' in rows[0] else '?'}; cases from "
      "[bench/accuracy/manifest.json](../bench/accuracy/manifest.json).\n")
    w("Each case samples points on a mesh (area-uniform, face normals; or takes its vertices), or simulates a scan "
      "of it, or fuses real depth frames; places the cameras and labels each point truly visible or hidden. On meshes "
      "the truth is ray cast (Embree, tolerance 1e-4 of the diagonal) at the point's exact position on the surface "
      "(before any noise; an outlier's at its own position): visible when it lands in the image and the ray from the "
      "eye first meets the mesh there. On real frames it is each held-out frame's own measured depth "
      "(include/pointvis/scan_simulation.h, depth_image_labels). Operators: **in-view**: every point that lands in "
      "the image is called visible, the trivial baseline an operator must beat; **paper**: the paper's three stages, "
      "one point per pixel, k = 20; **ours**: `pointvis visible --mode surface` with its defaults (normals estimated "
      "when the cloud has none); **cull+depth**: the paper without its window filter; **HPR**: Katz et al.'s hidden "
      "point removal through Open3D's `PointCloud.hidden_point_removal`, at its documented radius (diameter x 100) "
      "and at the best radius of a sweep (diameter x 10^e), picked per case by mean F1, its mask ANDed with the "
      "in-image mask. All numbers are means over the views of a case.\n")
    for note in notes:
        w(note + "\n")
    w("## Point F1\n")
    for split, title in SPLITS:
        subset = [r for r in rows if r["split"] == split]
        if subset:
            w(f"### {title}\n")
            f1_table(w, subset)
    w("## Targets of issue 11\n")
    targets_issue_11(w, rows)
    w("## Precision and recall\n")
    w("| case | in-view P | paper P | paper R | ours P | ours R | cull+depth P | cull+depth R | HPR best P | HPR best R |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} | {f4(r['in_view']['precision'])} | {f4(r['paper']['precision'])} | {f4(r['paper']['recall'])} | "
          f"{f4(r['ours']['precision'])} | {f4(r['ours']['recall'])} | {f4(r['cull_depth']['precision'])} | "
          f"{f4(r['cull_depth']['recall'])} | {f4(r['hpr_best']['precision'])} | {f4(r['hpr_best']['recall'])} |")
    w("")
    w("## The paper's one-point-per-pixel rule\n")
    w("Pixel precision: displayed pixels (those holding a point called visible) that show a truly visible "
      "point. Recall ceiling: pixels holding a truly visible point / truly visible points, the most any "
      "one-point-per-pixel rule can recall. Density: truly visible points per such pixel.\n")
    w("| case | paper pixel precision | cull+depth pixel precision | cull+depth point precision | recall ceiling | density |")
    w("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} | {f4(r['paper_pixel_precision'])} | {f4(r['cull_depth_pixel_precision'])} | "
          f"{f4(r['cull_depth']['precision'])} | {f4(r['recall_ceiling'])} | {r['density']:.2f} |")
    w("")
    w("## Open3D HPR: mean F1 over the radius sweep\n")
    w("Radius = d x 10^e, d the bounding-box diagonal of the points; Open3D documents e = 2.\n")
    exps = sorted({float(t[1:]) for r in rows for t in r["hpr_sweep_f1"]})
    w("| case | " + " | ".join(f"e = {e:g}" for e in exps) + " |")
    w("|---|" + "---:|" * len(exps))
    for r in rows:
        cells = []
        for e in exps:
            f1 = r["hpr_sweep_f1"].get(f"e{e:.1f}")
            cell = "" if f1 is None else f4(f1)
            cells.append(f"**{cell}**" if f1 is not None and e == r["hpr_best_exponent"] else cell)
        w(f"| {r['name']} | " + " | ".join(cells) + " |")
    w("")
    w("## Time per view (ms)\n")
    w("Single runs on a shared machine: read them as orders of magnitude. Normals: the estimate (and orientation) "
      "once per cloud, for clouds without normals.\n")
    w("| case | ground truth | normals (once) | paper | ours | cull+depth | HPR r=100d | HPR best r |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        normals = "" if r["ms_normals"] is None else f"{r['ms_normals']:.0f}"
        w(f"| {r['name']} | {r['ms_truth']:.1f} | {normals} | {r['paper']['ms']:.1f} | {r['ours']['ms']:.1f} | "
          f"{r['cull_depth']['ms']:.1f} | {r['ms_hpr_documented']:.1f} | {r['ms_hpr_best']:.1f} |")
    w("")
    w("## Targets of issue 3\n")
    old = [r for r in rows if r["split"] == "issue-3"]
    with_normals = [r for r in old if r["with_normals"] and r["noise"] == 0]
    without = [r for r in old if not r["with_normals"]]
    noisy = [r for r in old if r["noise"] >= 0.005]

    def target(label, subset, key, threshold):
        if not subset:
            return f"| {label} | - | no case |"
        worst = min(subset, key=lambda r: r[key]["f1"] if isinstance(r[key], dict) else r[key])
        value = worst[key]["f1"] if isinstance(worst[key], dict) else worst[key]
        return f"| {label} | {value:.4f} ({worst['name']}) | {'met' if value >= threshold else '**missed**'} |"
    w("| target | worst case | |")
    w("|---|---|---|")
    w(target("ours F1 >= 0.98 with normals", with_normals, "ours", 0.98))
    w(target("ours F1 >= 0.96 without normals", without, "ours", 0.96))
    w(target("ours F1 >= 0.95 at 0.5 % noise", noisy, "ours", 0.95))
    lost = [r for r in old if r["ours_at_least_hpr_views"] < r["views"]]
    w(f"| ours >= HPR best radius on every model and view | {len(lost)} case(s) with a view lost"
      f"{': ' + ', '.join(r['name'] for r in lost) if lost else ''} | {'met' if not lost else '**missed**'} |")
    dragon = [r for r in old if r["name"] == "dragon-100k"]
    if dragon:
        v = dragon[0]["paper_pixel_precision"]
        w(f"| paper pixel precision >= 0.99 on the dragon at 1024x1024 | {v:.4f} (dragon-100k) | "
          f"{'met' if v >= 0.99 else '**missed**'} |")
    w("")
    w("## Cases\n")
    w("| case | split | model or scan | points | noise (of diagonal) | outliers | non-uniform | normals | HPR exponents |")
    w("|---|---|---|---|---:|---:|---|---|---|")
    for c in manifest["cases"]:
        if "scan" in c or "scan_file" in c:
            model = case_kind(c) + (f" over scene '{c['scan']['scene']}'" if "scan" in c else f" ({c['scan_file']})")
            points = "from the scan"
        else:
            model = c.get("model") or f"scene '{c['scene']}': " + ", ".join(
                pathlib.Path(m).stem for m in manifest["scenes"][c["scene"]]["models"])
            points = "vertices" if c.get("vertices") else str(c["points"])
        w(f"| {c['name']} | {c['split']} | {model} | {points} | {c['noise']} | {c.get('outliers', 0)} | "
          f"{'yes' if c['nonuniform'] else ''} | {'removed' if c['no_normals'] else 'face'} | {c['hpr_exponents']} |")
    w("")
    w("Per-view numbers, error images (found: grey-green, missed: blue, hidden but called visible: red) and "
      "an F1-against-density plot are in each case's index.html under the output folder.\n")
    return "\n".join(out)


def kept_sections(doc_path):
    """The hand-written sections of an earlier report: what lies between the generated introduction
    and the first generated table (## Point F1), so that regenerating the tables keeps the history
    of what each change measured. Empty for a missing file or one without them."""
    if not doc_path.exists():
        return []
    lines = doc_path.read_text().splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("## ")), None)
    end = next((i for i, line in enumerate(lines) if line == "## Point F1"), None)
    if start is None or end is None or start >= end:
        return []
    text = "\n".join(lines[start:end]).strip()
    return [text] if text else []


def report_case(case, result, args):
    """The row of one case, printed as it comes."""
    if args.no_hpr:
        views = result["views"]
        row = {"name": case["name"], "split": case["split"], "points": result["points"], "views": len(views),
               "wall_s": result["wall_s"], "operators": {}}
        for op, s in result["summary"].items():
            f1s = [v["operators"][op]["f1"] for v in views]
            row["operators"][op] = {"f1": s["f1"], "min_f1": min(f1s), "precision": s["precision"],
                                    "recall": s["recall"]}
        print(f"  {case['name']} ({result['points']} points, {len(views)} views, {row['wall_s']:.0f} s): " +
              ", ".join(f"{op} {o['f1']:.4f} (min {o['min_f1']:.4f})" for op, o in row["operators"].items()),
              flush=True)
        return row
    row = summarize(case, result)
    row["open3d"] = result["hpr"]["open3d"]
    if not args.quiet:
        print(f"  paper F1 {row['paper']['f1']:.4f}, ours {row['ours']['f1']:.4f}, "
              f"HPR r=100d {row['hpr_documented']['f1']:.4f}, HPR best {row['hpr_best']['f1']:.4f} "
              f"({row['best_tag']}), {row['wall_s']:.0f} s", flush=True)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pointvis", required=True, help="the built pointvis binary")
    parser.add_argument("--manifest", default=str(HERE / "manifest.json"))
    parser.add_argument("--out", default="/tmp/pointvis-accuracy", help="folder for the per-case results")
    parser.add_argument("--doc", default=str(ROOT / "docs" / "accuracy.md"), help="the Markdown report to write")
    parser.add_argument("--cases", help="comma-separated case names (default: all); the doc then lists only them")
    parser.add_argument("--no-images", action="store_true", help="skip the error images (faster)")
    parser.add_argument("--note", action="append", default=[],
                        help="a Markdown file whose text goes under the introduction; without any, the hand-written "
                             "sections of the --doc being replaced (from its first '## ' heading to '## Point F1') are kept")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--reuse-hpr", action="store_true",
                        help="take Open3D's HPR sweep of each case from an earlier run into the same --out (its "
                             "hpr.json, hpr_sweep.json and kept masks), checked against the case's points: only our "
                             "operators are run again")
    parser.add_argument("--jobs", type=int, default=1,
                        help="cases run at once (each is a chain of processes: pointvis eval, Open3D's HPR); the "
                             "report is the same whatever the count, only its times are not comparable")
    parser.add_argument("--no-hpr", action="store_true",
                        help="skip Open3D's HPR: print each case's operators (mean and min F1, the in-view baseline "
                             "beside them) and write OUT/summary-no-hpr.json instead of the doc")
    args = parser.parse_args()

    pointvis = pathlib.Path(args.pointvis).resolve()
    manifest = json.loads(pathlib.Path(args.manifest).read_text())
    cases = [{**manifest["defaults"], **c} for c in manifest["cases"]]
    if args.cases:
        wanted = args.cases.split(",")
        unknown = set(wanted) - {c["name"] for c in cases}
        if unknown:
            sys.exit(f"unknown case(s): {', '.join(sorted(unknown))}")
        cases = [c for c in cases if c["name"] in wanted]
    manifest["cases"] = cases
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    version = run([pointvis, "--version"], True).strip()

    if args.jobs < 1:
        sys.exit(f"--jobs {args.jobs}: expected at least 1")
    if args.reuse_hpr and args.no_hpr:
        sys.exit("--reuse-hpr and --no-hpr: give one")
    start = time.time()
    # Every case's inputs first, in case order on this thread (cases share the scenes they build),
    # then the cases on `jobs` threads, each waiting on its own processes; their rows come back in
    # case order.
    prepared = []
    for case in cases:
        folder = out / case["name"]
        folder.mkdir(exist_ok=True)
        model, scan_spec, cameras = None, None, None
        if "scan" in case or "scan_file" in case:
            scan_spec = prepare_scan_spec(manifest, case, out, folder)
        elif "scene" in case:
            model, box = prepare_scene(manifest, case["scene"], out)
            if box is not None:  # a ground scene: cameras around the objects, some grazing the floor
                cameras = folder / "views.json"
                cameras.write_text(json.dumps(ground_cameras(box, case["cameras"], case["size"]), indent=1))
        else:
            model = ROOT / case["model"]
        prepared.append((case, model, folder, scan_spec, cameras))

    def run_prepared(item):
        case, model, folder, scan_spec, cameras = item
        if not args.quiet:
            print(f"{case['name']}:", flush=True)
        return run_case(pointvis, case, model, folder, not args.no_images, args.quiet, scan_spec, cameras,
                        hpr=not args.no_hpr, reuse_hpr=args.reuse_hpr)

    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = pool.map(run_prepared, prepared)
        try:
            for (case, *_), result in zip(prepared, results):
                rows.append(report_case(case, result, args))
        except BaseException:  # a case failed (run exits with its message): start no other
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    total = time.time() - start
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = children.ru_utime + children.ru_stime

    if args.no_hpr:
        (out / "summary-no-hpr.json").write_text(json.dumps(rows, indent=2) + "\n")
        return
    command = REGENERATE + (f" --cases {args.cases}" if args.cases else "")
    notes = [pathlib.Path(n).read_text().strip() for n in args.note]
    if not args.note:
        notes = kept_sections(pathlib.Path(args.doc))
    doc = markdown(rows, manifest, total, cpu, version, command, notes, args.jobs, args.reuse_hpr)
    doc_path = pathlib.Path(args.doc)
    doc_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = doc_path.with_suffix(".md.tmp")
    tmp.write_text(doc)
    tmp.replace(doc_path)
    (out / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    links = "".join(f"<li><a href=\"{r['name']}/index.html\">{r['name']}</a>: ours F1 {r['ours']['f1']:.4f}</li>\n"
                    for r in rows)
    (out / "index.html").write_text("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                                    "<title>pointvis accuracy</title></head><body><h1>pointvis accuracy</h1>\n"
                                    f"<p>Table: {doc_path}</p><ul>\n{links}</ul></body></html>\n")
    if not args.quiet:
        print(f"wrote {doc_path} and {out / 'index.html'} in {total:.0f} s ({cpu:.0f} s CPU)")


if __name__ == "__main__":
    main()
