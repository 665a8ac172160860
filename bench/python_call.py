#!/usr/bin/env python3
"""pointvis.visible() against the C++ call on the same arrays, in one run (issue 13: Python within
10 % of the C++ call). A measurement, not a test.

Samples N points on the bundled dragon (pointvis.sample, face normals), writes them with a camera
that frames them, runs bench/visible_call_bench.cpp on those files (compute_visible_mask with a
reused scratch, and compute_visible_masks with one camera, which visible() calls), then times
pointvis.visible() on the arrays read back from the same file (C-contiguous float32, so no copy)
with the same mode, threads and point spacing. Runs alternate between the two configuration by
configuration, so both see the same machine; each round gives a ratio, and the ratios quoted are
the medians of those.

  /usr/bin/python3 bench/python_call.py --build build [--points 1000000] [--reps 5] [--rounds 7]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build", help="build folder with python/ and bench/pointvis_bench")
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--reps", type=int, default=5, help="repetitions per call, configuration and round (median)")
    parser.add_argument("--rounds", type=int, default=7, help="alternations between C++ and Python")
    parser.add_argument("--min-time", type=float, default=0.1,
                        help="Google Benchmark's least seconds per C++ repetition (--benchmark_min_time)")
    parser.add_argument("--json", help="also write the table's rows to this file (bench/targets.py reads it)")
    args = parser.parse_args()
    build = (ROOT / args.build).resolve() if not os.path.isabs(args.build) else pathlib.Path(args.build)
    sys.path.insert(0, str(build / "python"))
    import numpy as np
    import pointvis

    work = pathlib.Path(tempfile.mkdtemp(prefix="pointvis-python-call-"))
    sampled = pointvis.sample(str(ROOT / "data" / "dragon_res2.ply"), n=args.points, seed=1)
    cloud = work / "cloud.ply"
    pointvis.write(str(cloud), sampled["positions"], normals=sampled["normals"])
    data = pointvis.read(str(cloud))
    points, normals = data["positions"], data["normals"]
    assert points.dtype == np.float32 and points.flags["C_CONTIGUOUS"]
    camera = pointvis.Camera.framing(points)
    (work / "cam.json").write_text(camera.to_json())
    spacing = pointvis.estimate_point_spacing(points)
    env = dict(os.environ, POINTVIS_BENCH_CLOUD=str(cloud), POINTVIS_BENCH_CAMERA=str(work / "cam.json"))

    configs = [(mode, threads) for mode in ("pixel", "surface") for threads in (1, 2)]
    # Per round and configuration: the C++ calls (one pointvis_bench process, this configuration
    # only), then the Python calls, so the two sit seconds apart; each round's medians give a ratio,
    # and the table's ratios are the medians of those paired ratios (a whole-suite C++ run, then a
    # whole Python run, read 1.19 one time and 1.00 the next on this shared machine).
    cpp = {}       # (call, mode, threads) -> per-round medians, ms
    py_times = {}  # (mode, threads) -> per-round medians, ms
    for _ in range(args.rounds):
        for mode, threads in configs:
            surface = 1 if mode == "surface" else 0
            out = subprocess.run([str(build / "bench" / "pointvis_bench"),
                                  f"--benchmark_filter=VisibleCallMasks?/surface:{surface}/threads:{threads}/",
                                  f"--benchmark_repetitions={args.reps}", f"--benchmark_min_time={args.min_time}",
                                  "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                                 env=env, check=True, capture_output=True, text=True)
            for b in json.loads(out.stdout)["benchmarks"]:
                if b.get("aggregate_name") != "median":
                    continue
                call = "mask" if b["run_name"].startswith("BM_VisibleCallMask/") else "masks"
                cpp.setdefault((call, mode, threads), []).append(b["real_time"])  # ms
            pointvis.visible(points, camera, normals=normals, mode=mode, threads=threads, point_spacing=spacing)  # warm
            times = []
            for _ in range(args.reps):
                t0 = time.perf_counter()
                pointvis.visible(points, camera, normals=normals, mode=mode, threads=threads, point_spacing=spacing)
                times.append((time.perf_counter() - t0) * 1000)
            py_times.setdefault((mode, threads), []).append(statistics.median(times))

    print(f"{args.points} points sampled on the dragon with face normals, camera {camera.width}x{camera.height} "
          f"(Camera.framing); {args.rounds} rounds, each of {args.reps} repetitions per call and configuration "
          f"side by side; medians of the rounds' medians, ratios the medians of the rounds' ratios; load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print()
    print("| mode | threads | compute_visible_mask ms | compute_visible_masks ms | pointvis.visible() ms | "
          "visible() / compute_visible_masks | visible() / compute_visible_mask |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    rows = []
    for mode, threads in configs:
        mask, masks, py = cpp[("mask", mode, threads)], cpp[("masks", mode, threads)], py_times[(mode, threads)]
        over_masks = statistics.median(p / m for p, m in zip(py, masks))
        over_mask = statistics.median(p / m for p, m in zip(py, mask))
        print(f"| {mode} | {threads} | {statistics.median(mask):.2f} | {statistics.median(masks):.2f} | "
              f"{statistics.median(py):.2f} | {over_masks:.3f} | {over_mask:.3f} |")
        rows.append(dict(mode=mode, threads=threads, compute_visible_mask_ms=statistics.median(mask),
                         compute_visible_masks_ms=statistics.median(masks), python_ms=statistics.median(py),
                         python_over_mask=over_mask, python_over_masks=over_masks))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(dict(points=args.points, reps=args.reps, rounds=args.rounds,
                                                           rows=rows), indent=1))
    print(f"\nwork folder: {work}")


if __name__ == "__main__":
    main()
