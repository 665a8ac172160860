#!/usr/bin/env python3
"""Regenerates the malformed-PCD corpus beside this script (tests/io/pcd_test.cpp reads it).

Every file is small and broken in exactly one way; the table in pcd_test.cpp names, for each file,
the problem the reader must report and the line (header, ascii data) or the point and byte offset
(binary data) it must name. Run: python3 make_corpus.py
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def header(fields="x y z", size="4 4 4", type_="F F F", count="1 1 1", width=2, height=1, points=None,
           data="ascii", extra=""):
    lines = ["# .PCD v0.7 - corpus", "VERSION 0.7", "FIELDS " + fields, "SIZE " + size, "TYPE " + type_]
    if count is not None:
        lines.append("COUNT " + count)
    lines += ["WIDTH %d" % width, "HEIGHT %d" % height, "VIEWPOINT 0 0 0 1 0 0 0"]
    lines.append("POINTS %d" % (width * height if points is None else points))
    lines += extra.splitlines()
    lines.append("DATA " + data)
    return "\n".join(lines) + "\n"   # the DATA line is line 11 (12 with one extra line)


def xyz(*points):
    return b"".join(struct.pack("<3f", *p) for p in points)


# ---- header problems -------------------------------------------------------------------------
write("no_data_line.pcd", header().replace("DATA ascii\n", ""))
write("unknown_keyword.pcd", header(extra="COLOUR yes") + "0 0 0\n1 1 1\n")
write("unknown_field_type.pcd", header(type_="F F Q") + "0 0 0\n1 1 1\n")
write("bad_field_size.pcd", header(size="4 4 2") + "0 0 0\n1 1 1\n")
write("size_count_mismatch.pcd", header(size="4 4") + "0 0 0\n1 1 1\n")
write("missing_z.pcd", header(fields="x y", size="4 4", type_="F F", count="1 1") + "0 0\n1 1\n")
write("partial_normals.pcd", header(fields="x y z normal_x normal_y", size="4 4 4 4 4", type_="F F F F F",
                                    count="1 1 1 1 1") + "0 0 0 0 1\n1 1 1 0 1\n")
write("points_not_width_times_height.pcd", header(width=2, height=2, points=3) + "0 0 0\n" * 3)
write("count_not_a_number.pcd", header().replace("WIDTH 2", "WIDTH two") + "0 0 0\n1 1 1\n")
write("unknown_data.pcd", header(data="hex"))
write("rgb_wrong_size.pcd", header(fields="x y z rgb", size="4 4 4 2", type_="F F F U", count="1 1 1 1") +
      "0 0 0 1\n1 1 1 1\n")

# ---- ascii data problems ---------------------------------------------------------------------
write("non_numeric_ascii.pcd", header(width=3) + "0 0 0\n1 abc 1\n2 2 2\n")           # data line 13
write("too_few_values_ascii.pcd", header(width=2) + "0 0 0\n1 1\n")                    # line 13
write("too_many_values_ascii.pcd", header(width=2) + "0 0 0 0\n1 1 1\n")               # line 12
write("too_few_points_ascii.pcd", header(width=3) + "0 0 0\n1 1 1\n")                  # ends at line 13
write("too_many_points_ascii.pcd", header(width=2) + "0 0 0\n1 1 1\n2 2 2\n")          # line 14
write("huge_count_ascii.pcd", header(width=1000000000) + "0 0 0\n")
write("integer_field_float_value.pcd", header(fields="x y z label", size="4 4 4 4", type_="F F F U",
                                              count="1 1 1 1") + "0 0 0 1\n1 1 1 2.5\n")  # line 13

# ---- binary data problems --------------------------------------------------------------------
write("truncated_binary.pcd", header(width=4, data="binary").encode() + xyz((0, 0, 0), (1, 1, 1), (2, 2, 2))[:30])
write("huge_count_binary.pcd", header(width=1000000000, data="binary").encode() + xyz((0, 0, 0)))
write("trailing_bytes_binary.pcd", header(width=2, data="binary").encode() + xyz((0, 0, 0), (1, 1, 1)) + b"\0\0\0")

# ---- binary_compressed problems (payload: uint32 compressed size, uint32 size, LZF bytes) --------
write("compressed_truncated_sizes.pcd", header(data="binary_compressed").encode() + b"\0\0\0")
write("compressed_wrong_size.pcd", header(data="binary_compressed").encode() + struct.pack("<II", 4, 100) + b"\0" * 4)
# 0xFF: a back reference before the start of the output, which LZF refuses.
write("compressed_corrupt.pcd", header(data="binary_compressed").encode() + struct.pack("<II", 5, 24) + b"\xff" * 5)
write("compressed_huge_count.pcd", header(width=1000000000, data="binary_compressed").encode() +
      struct.pack("<II", 4, 12) + b"\0" * 4)
