#!/usr/bin/env python3
"""Many views from Python: pointvis.visible once per camera against one pointvis.visible_views call
on the same arrays, checked row by row (a measurement, not a test). Run with the built module on
PYTHONPATH and Debian's /usr/bin/python3 (numpy):

  PYTHONPATH=build/python /usr/bin/python3 bench/python_views.py CLOUD.ply CAMERAS.json [--views 5 100]

CAMERAS.json: a list of cameras in the --camera format (`pointvis visible --cameras`). The cloud's
normals are used where it has them; without them both paths estimate them, visible on every call.
"""
import argparse
import json
import time

import pointvis


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("cloud")
    parser.add_argument("cameras")
    parser.add_argument("--views", type=int, nargs="+", default=[5, 100])
    parser.add_argument("--mode", default="surface")
    args = parser.parse_args()
    with open(args.cameras) as f:
        cameras = [pointvis.Camera.from_json(c) for c in json.load(f)]
    cloud = pointvis.read(args.cloud)
    points, normals = cloud["positions"], cloud.get("normals")
    kind = "normals" if normals is not None else "no normals"
    print(f"| {args.cloud} ({len(points)} points, {kind}), {args.mode} | views | visible per camera s | visible_views s | ratio |")
    print("|---|---:|---:|---:|---:|")
    for views in args.views:
        cams = cameras[:views]
        start = time.perf_counter()
        one_by_one = [pointvis.visible(points, cam, normals=normals, mode=args.mode) for cam in cams]
        apart = time.perf_counter() - start
        start = time.perf_counter()
        rows = pointvis.visible_views(points, cams, normals=normals, mode=args.mode)
        together = time.perf_counter() - start
        for i, mask in enumerate(one_by_one):
            if not (rows[i] == mask).all():
                raise SystemExit(f"view {i}: visible_views' row differs from visible's mask")
        print(f"| | {len(cams)} | {apart:.2f} | {together:.2f} | {apart / together:.1f} |")


if __name__ == "__main__":
    main()
