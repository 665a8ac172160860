#!/usr/bin/env python3
"""Regenerates the malformed-PTS corpus beside this script (tests/io/text_columns_test.cpp reads it).

Every file is small and broken in exactly one way; the table in text_columns_test.cpp names, for
each file, the problem the reader must report and the line it must name. Run: python3 make_corpus.py
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def write(name, text):
    with open(os.path.join(HERE, name), "w", newline="") as f:
        f.write(text)


write("count_too_high.pts", "3\n0 0 0\n1 1 1\n")                           # ends after 2 of 3 (line 1)
write("count_too_low.pts", "1\n0 0 0\n1 1 1\n")                            # line 3: more than 1
write("second_block_too_early.pts", "3\n0 0 0\n2\n1 1 1\n2 2 2\n")         # line 3
write("count_not_a_number.pts", "three\n0 0 0\n")                          # line 1
write("negative_count.pts", "-2\n0 0 0\n")                                 # line 1
write("huge_count.pts", "1000000000\n0 0 0\n")                             # line 1
write("non_numeric.pts", "2\n0 0 0 5\n1 x 1 5\n")                          # line 3, column 2
write("colour_out_of_range.pts", "1\n0 0 0 5 255 256 0\n")                 # line 2, column 6
write("column_count_changes.pts", "2\n0 0 0 5\n1 1 1\n")                   # line 3
write("five_columns.pts", "1\n0 0 0 1 2\n")                                # line 2
