#!/usr/bin/env python3
"""Regenerates the malformed-LAS corpus beside this script (tests/io/las_test.cpp reads it).

Every file is small and broken in exactly one way; the table in las_test.cpp names, for each file,
the problem the reader must report and the byte offset (and point) it must name. Field offsets
are those of the ASPRS LAS 1.4 R15 specification. Run: python3 make_corpus.py
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
STANDARD_LENGTH = [20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67]


def header(minor=2, point_format=0, record_length=None, count=0, count64=None, vlr_count=0, offset_to_points=None,
           header_size=None, scale=(0.01, 0.01, 0.01), offset=(0.0, 0.0, 0.0)):
    size = {2: 227, 3: 235, 4: 375}.get(minor, 227)
    if header_size is None:
        header_size = size
    if record_length is None:
        record_length = STANDARD_LENGTH[point_format & 0x3F] if (point_format & 0x3F) < 11 else 20
    if offset_to_points is None:
        offset_to_points = header_size
    h = bytearray(size)
    h[0:4] = b"LASF"
    h[24] = 1
    h[25] = minor
    h[26:26 + 8] = b"corpus"[:8].ljust(8, b"\0")
    struct.pack_into("<H", h, 94, header_size)
    struct.pack_into("<I", h, 96, offset_to_points)
    struct.pack_into("<I", h, 100, vlr_count)
    struct.pack_into("<B", h, 104, point_format)
    struct.pack_into("<H", h, 105, record_length)
    struct.pack_into("<I", h, 107, count)
    struct.pack_into("<3d", h, 131, *scale)
    struct.pack_into("<3d", h, 155, *offset)
    if minor >= 4:
        struct.pack_into("<Q", h, 247, count if count64 is None else count64)
    return bytes(h)


def point(x, y, z, length=20):
    record = bytearray(length)
    struct.pack_into("<3i", record, 0, x, y, z)
    return bytes(record)


def points(n, length=20):
    return b"".join(point(i, 2 * i, 3 * i, length) for i in range(n))


def vlr(user_id, record_id, payload):
    return struct.pack("<H16sHH32s", 0, user_id.encode(), record_id, len(payload), b"") + payload


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)


# ---- header problems -------------------------------------------------------------------------
write("bad_signature.las", b"LASX" + header(count=1)[4:] + points(1))
write("truncated_header.las", header(count=1)[:100])
write("bad_version.las", header(count=1)[:25] + bytes([7]) + header(count=1)[26:] + points(1))
write("header_size_too_small.las", header(minor=4, header_size=227, offset_to_points=375, count=1) + points(1))
write("offset_inside_header.las", header(count=1, offset_to_points=100) + points(1))
write("offset_past_end.las", header(count=0, offset_to_points=5000))
write("unknown_point_format.las", header(point_format=11, record_length=20, count=1) + points(1))
write("record_length_too_short.las", header(point_format=3, record_length=30, count=1) + points(1, 30))
write("zero_scale.las", header(count=1, scale=(0.01, 0.0, 0.01)) + points(1))
write("nan_offset.las", header(count=1, offset=(0.0, 0.0, float("nan"))) + points(1))
write("counts_disagree.las", header(minor=4, count=2, count64=3) + points(3))
write("vlr_past_point_data.las", header(count=1, vlr_count=2, offset_to_points=227 + 54 + 4) +
      vlr("corpus", 1, b"abcd") + points(1))
write("vlr_overruns_point_data.las", header(count=1, vlr_count=1, offset_to_points=227 + 54 + 4) +
      vlr("corpus", 1, b"abcdefgh")[:54 + 4] + points(1))

# ---- point data problems ---------------------------------------------------------------------
write("truncated_points.las", header(count=4) + points(4)[:70])            # 3 records and 10 bytes
write("huge_count.las", header(count=4000000000) + points(2))
write("huge_count_64bit.las", header(minor=4, point_format=6, count=0, count64=10 ** 12) + points(2, 30))

# ---- compressed ------------------------------------------------------------------------------
write("laz_format_bit.las", header(point_format=0x80 | 3, record_length=34, count=1) + points(1, 34))
write("laz_vlr.las", header(count=1, vlr_count=1, offset_to_points=227 + 54 + 2) +
      vlr("laszip encoded", 22204, b"\0\0") + points(1))
