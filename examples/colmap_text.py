"""A COLMAP text model of pointvis cameras, as a reconstruction would hand it over: cameras.txt
(one PINHOLE camera per image) and images.txt (world-to-camera poses, p_cam = R(q) p_world + t).
For colorize_demo.py and the Python tests of colouring (python/tests/test_colorize.py), which
photograph a scene from known cameras and colour it back from the model.
"""
import os

import numpy as np


def quaternion_from_rotation(r):
    """Hamilton quaternion (qw, qx, qy, qz) of a rotation matrix (Shepperd's method: from the largest
    of the trace and the diagonal, so that no division is by a small number), with qw >= 0 as
    COLMAP writes it."""
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q if q[0] >= 0 else -q


def write_colmap_model(folder, cams, names):
    """folder/cameras.txt and folder/images.txt for the pointvis.Camera list `cams`, image i + 1
    named names[i] and taken with camera i + 1. Numbers are written with repr, so they read back
    exactly."""
    with open(os.path.join(folder, "cameras.txt"), "w") as f:
        f.write("# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n")
        for i, c in enumerate(cams):
            f.write(f"{i + 1} PINHOLE {c.width} {c.height} {c.fx!r} {c.fy!r} {c.cx!r} {c.cy!r}\n")
    with open(os.path.join(folder, "images.txt"), "w") as f:
        f.write("# Image list with two lines of data per image:\n"
                "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n")
        for i, (c, name) in enumerate(zip(cams, names)):
            m = c.world_to_camera
            q, t = quaternion_from_rotation(m[:3, :3]), m[:3, 3]
            pose = " ".join(repr(float(v)) for v in [*q, *t])
            f.write(f"{i + 1} {pose} {i + 1} {name}\n\n")  # an empty POINTS2D line: no observations
