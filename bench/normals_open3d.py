#!/usr/bin/env python3
"""Normal estimation: `pointvis normals` against Open3D 0.16 on the same file, in one run (issue 11:
"normals at the speed of the machine ... measured against Open3D's estimate_normals +
orient_normals_*"). A measurement, not a test; run with /usr/bin/python3 (python3-open3d).

Each row is a whole process (read the file, estimate, orient, write a PLY with normals), wall and
CPU seconds, medians of --reps runs, the rows interleaved so all see the same machine:
  pointvis normals CLOUD -o OUT.ply                      (16 neighbours, oriented: the default)
  Open3D estimate_normals(KNN 16)                         (unoriented)
  Open3D estimate_normals + orient_normals_towards_camera_location (the cheap orientation)
  Open3D estimate_normals + orient_normals_consistent_tangent_plane(16)   (--consistent; slow)

  /usr/bin/python3 bench/normals_open3d.py --pointvis build/cli/pointvis CLOUD [--reps 3] [--consistent]
"""
import argparse
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

OPEN3D = r'''
import sys
import open3d as o3d
cloud, out, orient = sys.argv[1], sys.argv[2], sys.argv[3]
pcd = o3d.io.read_point_cloud(cloud)
pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
if orient == "camera":
    pcd.orient_normals_towards_camera_location([0.0, 0.0, 0.0])
elif orient == "consistent":
    pcd.orient_normals_consistent_tangent_plane(16)
o3d.io.write_point_cloud(out, pcd)
'''


def timed(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cloud", help="a point cloud without normals (.ply)")
    parser.add_argument("--pointvis", required=True)
    parser.add_argument("--base", help="another pointvis CLI, measured in the same run")
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--consistent", action="store_true", help="also Open3D's consistent tangent-plane orientation")
    args = parser.parse_args()
    work = pathlib.Path(tempfile.mkdtemp(prefix="pointvis-normals-"))
    script = work / "o3d.py"
    script.write_text(OPEN3D)
    rows = [("pointvis normals (16 neighbours, oriented)", [args.pointvis, "normals", args.cloud, "-o", str(work / "pv.ply"), "-q"])]
    if args.base:
        rows.append(("pointvis normals, base", [args.base, "normals", args.cloud, "-o", str(work / "base.ply"), "-q"]))
    rows.append(("Open3D estimate_normals(KNN 16), unoriented", ["/usr/bin/python3", str(script), args.cloud, str(work / "o3d.ply"), "none"]))
    rows.append(("Open3D estimate_normals + orient_normals_towards_camera_location",
                 ["/usr/bin/python3", str(script), args.cloud, str(work / "o3d.ply"), "camera"]))
    if args.consistent:
        rows.append(("Open3D estimate_normals + orient_normals_consistent_tangent_plane(16)",
                     ["/usr/bin/python3", str(script), args.cloud, str(work / "o3d.ply"), "consistent"]))
    results = {label: [] for label, _ in rows}
    for r in range(args.reps):
        for label, cmd in rows:
            results[label].append(timed(cmd))
            print(f"{label} {r + 1}/{args.reps}: wall {results[label][-1][0]:.2f} s", file=sys.stderr, flush=True)
    print(f"{args.cloud}; medians of {args.reps} runs; load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}\n")
    print("| command (whole process: read, estimate, orient, write) | wall s | cpu s |")
    print("|---|---:|---:|")
    for label, _ in rows:
        print(f"| {label} | {statistics.median(t[0] for t in results[label]):.2f} | "
              f"{statistics.median(t[1] for t in results[label]):.2f} |")


if __name__ == "__main__":
    main()
