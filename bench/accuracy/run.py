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
import datetime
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
    import open3d as o3d
    vertices, faces, x = [], [], 0.0
    for model in scene["models"]:
        mesh = o3d.io.read_triangle_mesh(str(ROOT / model))
        v = np.asarray(mesh.vertices, dtype=np.float64)
        f = np.asarray(mesh.triangles, dtype=np.int64)
        if len(f) == 0:
            sys.exit(f"{model}: no triangles")
        lo, hi = v.min(axis=0), v.max(axis=0)
        v = (v - (lo + hi) / 2) / np.linalg.norm(hi - lo)
        width = v[:, 0].max() - v[:, 0].min()
        v[:, 0] += x + width / 2
        x += width + scene["gap"]
        faces.append(f + sum(len(a) for a in vertices))
        vertices.append(v)
    v = np.concatenate(vertices).astype("<f4")
    f = np.concatenate(faces)
    header = (f"ply\nformat binary_little_endian 1.0\ncomment row scene of bench/accuracy/manifest.json\n"
              f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    face_records = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face_records["n"] = 3
    face_records["i"] = f
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode("ascii") + v.tobytes() + face_records.tobytes())


# ---- one case -----------------------------------------------------------------------------------
def eval_args(pointvis, case, model, folder):
    args = [pointvis, "eval", model, "-o", folder, "--views", case["views"], "--close-ups", case["close_ups"],
            "--size", case["size"], "--seed", case["seed"]]
    args += ["--vertices"] if case.get("vertices") else ["--points", case["points"]]
    if case["noise"]:
        args += ["--noise", case["noise"]]
    if case["nonuniform"]:
        args += ["--nonuniform"]
    if case["no_normals"]:
        args += ["--no-normals"]
    return args


def run_case(pointvis, case, model, folder, images, quiet):
    start = time.time()
    base = eval_args(pointvis, case, model, folder)
    # 1. points.ply and cameras.json, for HPR to run on exactly the same points and cameras.
    run(base + ["--no-images", "--quiet"], quiet)
    # 2. HPR at every radius of the sweep.
    run([PYTHON, HERE / "hpr_open3d.py", folder, "--exponents", case["hpr_exponents"], "--quiet"], quiet)
    hpr = json.loads((folder / "hpr.json").read_text())
    masks = lambda tags: sum((["--operator-mask", f"hpr-{r['tag']}={folder / r['masks']}"]
                              for r in hpr["radii"] if r["tag"] in tags), [])
    # 3. Every radius scored, to pick the best one by mean F1.
    run(base + masks({r["tag"] for r in hpr["radii"]}) + ["--no-images", "--quiet"], quiet)
    sweep = json.loads((folder / "eval.json").read_text())
    best = max((r["tag"] for r in hpr["radii"]), key=lambda t: sweep["summary"][f"hpr-{t}"]["f1"])
    # 4. The report of the case: our operators, HPR at its documented and at its best radius.
    keep = {hpr["documented_tag"], best}
    run(base + masks(keep) + ["--quiet"] + ([] if images else ["--no-images"]), quiet)
    for r in hpr["radii"]:  # the other radii's masks are in the sweep's numbers; they are large
        if r["tag"] not in keep:
            for view in range(len(sweep["views"])):
                (folder / r["masks"].format(view=view)).unlink(missing_ok=True)
    result = json.loads((folder / "eval.json").read_text())
    result["hpr"] = hpr
    result["hpr_best_tag"] = best
    result["hpr_sweep_f1"] = {r["tag"]: sweep["summary"][f"hpr-{r['tag']}"]["f1"] for r in hpr["radii"]}
    result["wall_s"] = time.time() - start
    return result


def summarize(case, result):
    s = result["summary"]
    views = result["views"]
    best = result["hpr_best_tag"]
    documented = result["hpr"]["documented_tag"]
    hpr_ms = {r["tag"]: float(np.mean(r["ms"])) for r in result["hpr"]["radii"]}
    ours_vs_best = [v["operators"]["ours"]["f1"] >= v["operators"][f"hpr-{best}"]["f1"] for v in views]
    mean = lambda key: float(np.mean([v[key] for v in views]))
    pixel = lambda op, key: float(np.mean([v["operators"][op]["pixel"][key] for v in views]))
    return {
        "name": case["name"], "points": result["points"], "size": case["size"], "views": len(views),
        "with_normals": not case["no_normals"], "noise": case["noise"],
        "paper": s["paper"], "ours": s["ours"], "cull_depth": s["paper-cull-depth"],
        "hpr_documented": s[f"hpr-{documented}"], "hpr_best": s[f"hpr-{best}"], "best_tag": best,
        "hpr_best_exponent": float(best[1:]), "hpr_sweep_f1": result["hpr_sweep_f1"],
        "ours_at_least_hpr_views": sum(ours_vs_best),
        "paper_pixel_precision": pixel("paper", "pixel_precision"),
        "cull_depth_pixel_precision": pixel("paper-cull-depth", "pixel_precision"),
        "recall_ceiling": mean("recall_ceiling"), "density": mean("density"),
        "ms_truth": mean("ms_ground_truth"), "ms_hpr_documented": hpr_ms[documented], "ms_hpr_best": hpr_ms[best],
        "wall_s": result["wall_s"],
    }


# ---- the report -----------------------------------------------------------------------------------
def f4(x):
    return f"{x:.4f}"


def markdown(rows, manifest, total_s, cpu_s, pointvis_version, command):
    out = []
    w = out.append
    w("# Accuracy against ray-cast ground truth\n")
    w(f"Regenerate with `{command}` from the repository root (builds nothing; this run took "
      f"{total_s:.0f} s, {cpu_s:.0f} s of CPU, on {os.cpu_count()} cores). Generated {datetime.date.today().isoformat()} by {pointvis_version}, "
      f"Open3D {rows[0]['open3d'] if rows and 'open3d' in rows[0] else '?'}; cases from "
      "[bench/accuracy/manifest.json](../bench/accuracy/manifest.json).\n")
    w("Each case samples points on a mesh (area-uniform, face normals; or takes its vertices), places "
      "the cameras (a Fibonacci sphere of framing views plus close-ups, where the points are sparse on "
      "screen; include/pointvis/eval.h) and labels a point truly visible when it lands in the image and "
      "the ray from the eye first meets the mesh at the point (Embree, tolerance 1e-4 of the diagonal). "
      "Operators: **paper**: the paper's three stages, one point per pixel, k = 20; **ours**: "
      "`pointvis visible --mode surface` with its defaults (normals estimated when the cloud has none); "
      "**cull+depth**: the paper without its window "
      "filter; **HPR**: Katz et al.'s hidden point removal through Open3D's "
      "`PointCloud.hidden_point_removal`, at its documented radius (diameter x 100) and at the best radius "
      "of a sweep (diameter x 10^e), picked per case by mean F1, its mask ANDed with the in-image mask. "
      "All numbers are means over the views of a case.\n")

    w("## Point F1\n")
    w("| case | points | image | views | paper | ours | cull+depth | HPR r=100d | HPR best | best r | ours >= HPR best |")
    w("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} | {r['points']} | {r['size']} | {r['views']} | {f4(r['paper']['f1'])} | "
          f"**{f4(r['ours']['f1'])}** | {f4(r['cull_depth']['f1'])} | {f4(r['hpr_documented']['f1'])} | "
          f"{f4(r['hpr_best']['f1'])} | d x 10^{r['hpr_best_exponent']:g} | "
          f"{r['ours_at_least_hpr_views']}/{r['views']} views |")
    w("")
    w("## Precision and recall\n")
    w("| case | paper P | paper R | ours P | ours R | cull+depth P | cull+depth R | HPR best P | HPR best R | ours min F1 |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} | {f4(r['paper']['precision'])} | {f4(r['paper']['recall'])} | "
          f"{f4(r['ours']['precision'])} | {f4(r['ours']['recall'])} | {f4(r['cull_depth']['precision'])} | "
          f"{f4(r['cull_depth']['recall'])} | {f4(r['hpr_best']['precision'])} | {f4(r['hpr_best']['recall'])} | "
          f"{f4(r['ours']['min_f1'])} |")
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
    w("Single runs on a shared machine: read them as orders of magnitude.\n")
    w("| case | ground truth (Embree) | paper | ours | cull+depth | HPR r=100d | HPR best r |")
    w("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} | {r['ms_truth']:.1f} | {r['paper']['ms']:.1f} | {r['ours']['ms']:.1f} | "
          f"{r['cull_depth']['ms']:.1f} | {r['ms_hpr_documented']:.1f} | {r['ms_hpr_best']:.1f} |")
    w("")
    w("## Targets of issue 3\n")
    with_normals = [r for r in rows if r["with_normals"] and r["noise"] == 0]
    without = [r for r in rows if not r["with_normals"]]
    noisy = [r for r in rows if r["noise"] >= 0.005]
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
    lost = [r for r in rows if r["ours_at_least_hpr_views"] < r["views"]]
    w(f"| ours >= HPR best radius on every model and view | {len(lost)} case(s) with a view lost"
      f"{': ' + ', '.join(r['name'] for r in lost) if lost else ''} | {'met' if not lost else '**missed**'} |")
    dragon = [r for r in rows if r["name"] == "dragon-100k"]
    if dragon:
        v = dragon[0]["paper_pixel_precision"]
        w(f"| paper pixel precision >= 0.99 on the dragon at 1024x1024 | {v:.4f} (dragon-100k) | "
          f"{'met' if v >= 0.99 else '**missed**'} |")
    w("")
    w("## Cases\n")
    w("| case | model | points | noise (of diagonal) | non-uniform | normals | HPR exponents |")
    w("|---|---|---|---:|---|---|---|")
    for c in manifest["cases"]:
        model = c.get("model") or f"scene '{c['scene']}': " + ", ".join(
            pathlib.Path(m).stem for m in manifest["scenes"][c["scene"]]["models"])
        points = "vertices" if c.get("vertices") else str(c["points"])
        w(f"| {c['name']} | {model} | {points} | {c['noise']} | {'yes' if c['nonuniform'] else ''} | "
          f"{'removed' if c['no_normals'] else 'face'} | {c['hpr_exponents']} |")
    w("")
    w("Per-view numbers, error images (found: grey-green, missed: blue, hidden but called visible: red) and "
      "an F1-against-density plot are in each case's index.html under the output folder.\n")
    return "\n".join(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pointvis", required=True, help="the built pointvis binary")
    parser.add_argument("--manifest", default=str(HERE / "manifest.json"))
    parser.add_argument("--out", default="/tmp/pointvis-accuracy", help="folder for the per-case results")
    parser.add_argument("--doc", default=str(ROOT / "docs" / "accuracy.md"), help="the Markdown report to write")
    parser.add_argument("--cases", help="comma-separated case names (default: all); the doc then lists only them")
    parser.add_argument("--no-images", action="store_true", help="skip the error images (faster)")
    parser.add_argument("--quiet", action="store_true")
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

    start = time.time()
    rows = []
    for case in cases:
        if not args.quiet:
            print(f"{case['name']}:", flush=True)
        if "scene" in case:
            model = out / "scenes" / f"{case['scene']}.ply"
            if not model.exists():
                build_row_scene(manifest["scenes"][case["scene"]], model)
        else:
            model = ROOT / case["model"]
        folder = out / case["name"]
        folder.mkdir(exist_ok=True)
        result = run_case(pointvis, case, model, folder, not args.no_images, args.quiet)
        row = summarize(case, result)
        row["open3d"] = result["hpr"]["open3d"]
        rows.append(row)
        if not args.quiet:
            print(f"  paper F1 {row['paper']['f1']:.4f}, ours {row['ours']['f1']:.4f}, "
                  f"HPR r=100d {row['hpr_documented']['f1']:.4f}, HPR best {row['hpr_best']['f1']:.4f} "
                  f"({row['best_tag']}), {row['wall_s']:.0f} s", flush=True)
    total = time.time() - start
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = children.ru_utime + children.ru_stime

    command = REGENERATE + (f" --cases {args.cases}" if args.cases else "")
    doc = markdown(rows, manifest, total, cpu, version, command)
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
