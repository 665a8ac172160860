#!/usr/bin/env python3
"""Regenerates the malformed-PLY corpus beside this script (tests/io/ply_test.cpp reads it).

Every file is small and broken in exactly one way; the test table in ply_test.cpp names, for each
file, the problem the reader must report and where. Run: python3 make_corpus.py
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def header(fmt, body):
    return ("ply\nformat %s 1.0\n%send_header\n" % (fmt, body)).encode()


XYZ = "property float x\nproperty float y\nproperty float z\n"
XYZN = XYZ + "property float nx\nproperty float ny\nproperty float nz\n"

# ---- header problems -------------------------------------------------------------------------
write("bad_magic.ply", "plx\nformat ascii 1.0\nelement vertex 1\n" + XYZ + "end_header\n0 0 0\n")
write("unknown_format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + XYZ + "end_header\n")
write("unknown_type.ply",
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float128 z\n"
      "end_header\n0 0 0\n")
write("missing_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + XYZ)
write("missing_vertex.ply", "ply\nformat ascii 1.0\nelement point 1\n" + XYZ + "end_header\n0 0 0\n")
write("missing_z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "end_header\n0 0\n")
# A NUL byte glued to a property name (a damaged header): said as such, not as "lacks 'x'".
write("nul_in_header.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\0\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n")
write("partial_normals.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + XYZ +
      "property float nx\nproperty float ny\nend_header\n0 0 0 0 1\n")
write("count_not_a_number.ply", "ply\nformat ascii 1.0\nelement vertex many\n" + XYZ + "end_header\n")
write("negative_count.ply", "ply\nformat ascii 1.0\nelement vertex -3\n" + XYZ + "end_header\n")
write("float_list_count.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + XYZ +
      "element face 1\nproperty list float int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")

# ---- counts that do not match the data ---------------------------------------------------------
# 10^12 vertices claimed, one present: must fail before allocating anything.
write("huge_count_binary.ply", header("binary_little_endian", "element vertex 1000000000000\n" + XYZ) +
      struct.pack("<3f", 1, 2, 3))
write("huge_count_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 1000000000000\n" + XYZ + "end_header\n1 2 3\n")
# 4 vertices declared, 2.5 present.
write("truncated_binary.ply", header("binary_little_endian", "element vertex 4\n" + XYZ) +
      struct.pack("<8f", 0, 0, 0, 1, 0, 0, 0, 1))
# The face list promises 3 indices, 2 follow.
write("truncated_binary_face.ply", header("binary_little_endian", "element vertex 3\n" + XYZ +
      "element face 1\nproperty list uchar int vertex_indices\n") +
      struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B2i", 3, 0, 1))
write("wrong_count_short_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + XYZ +
      "end_header\n0 0 0\n1 0 0\n0 1 0\n")
write("wrong_count_long_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + XYZ +
      "end_header\n0 0 0\n1 0 0\n0 1 0\n")

# ---- ascii records -----------------------------------------------------------------------------
write("non_numeric_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + XYZ +
      "end_header\n0 0 0\n1 0 0\n1.0 abc 3.0\n")
write("too_few_values_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + XYZ + "end_header\n0 0 0\n1 2\n")
write("extra_values_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + XYZ + "end_header\n0 0 0\n1 2 3 4\n")

# ---- invalid values ------------------------------------------------------------------------------
write("nan_coordinate_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + XYZ + "end_header\n0 0 0\n1 nan 0\n")
write("inf_coordinate_binary.ply", header("binary_little_endian", "element vertex 3\n" + XYZ) +
      struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, float("inf")))
write("zero_normal_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + XYZN +
      "end_header\n0 0 0 0 0 1\n1 0 0 0 0 0\n")
write("nan_normal_binary.ply", header("binary_big_endian", "element vertex 2\n" + XYZN) +
      struct.pack(">12f", 0, 0, 0, 0, 0, 1, 1, 0, 0, float("nan"), 0, 1))

# ---- faces ---------------------------------------------------------------------------------------
FOUR = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
FACE = "element face 2\nproperty list uchar int vertex_indices\n"
write("bad_face_index_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + XYZ + FACE +
      "end_header\n" + FOUR + "3 0 1 2\n3 0 1 7\n")
write("negative_face_index_binary.ply", header("binary_little_endian", "element vertex 4\n" + XYZ + FACE) +
      struct.pack("<12f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0) + struct.pack("<B3i", 3, 0, 1, 2) +
      struct.pack("<B3i", 3, 2, -1, 0))
write("degenerate_face_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + XYZ + FACE +
      "end_header\n" + FOUR + "3 0 1 2\n2 0 1\n")

# ---- valid edge case: no vertices is an empty cloud, not an error ---------------------------------
write("empty_cloud.ply", header("binary_little_endian", "element vertex 0\n" + XYZ))
