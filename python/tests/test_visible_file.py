# pointvis.visible_file (the streamed path, stream.h) against pointvis.visible on the same points:
# the masks must be equal entry by entry, for clouds with and without normals, both modes, several
# views, and any chunk size. Run by ctest (python_tests), which puts the built module on PYTHONPATH.
import math

import numpy as np
import pytest

import pointvis


def sphere(n=6000):
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    normals = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1).astype(np.float32)
    return normals.copy(), normals


def cameras():
    return [pointvis.Camera(width=48, height=40, eye=eye, target=[0, 0, 0], up=[0, 1, 0], fov_y_deg=50.0)
            for eye in ([0.0, 0.0, 3.0], [2.5, 0.5, 1.0], [-1.0, -2.0, -2.0])]


@pytest.mark.parametrize("with_normals", [True, False])
@pytest.mark.parametrize("mode", ["surface", "pixel"])
def test_streamed_masks_equal_the_in_memory_ones(tmp_path, with_normals, mode):
    points, normals = sphere()
    path = str(tmp_path / "sphere.ply")
    pointvis.write(path, points, normals=normals if with_normals else None)
    spacing = pointvis.estimate_point_spacing(points)
    cams = cameras()
    expected = np.stack([pointvis.visible(points, c, normals=normals if with_normals else None, mode=mode,
                                          estimate_normals=False, point_spacing=spacing) for c in cams])
    assert expected.any(axis=1).all() and not expected.all(axis=1).any()  # each view sees some, not all
    for chunk in (1000, 1 << 20):
        got = pointvis.visible_file(path, cams, mode=mode, point_spacing=spacing, chunk_points=chunk)
        assert got.shape == (len(cams), len(points)) and got.dtype == np.bool_
        np.testing.assert_array_equal(got, expected)
    bits = pointvis.visible_file(path, cams, mode=mode, point_spacing=spacing, packed=True)
    assert bits.shape == (len(cams), (len(points) + 7) // 8) and bits.dtype == np.uint8
    np.testing.assert_array_equal(np.unpackbits(bits, axis=1, bitorder="little")[:, :len(points)], expected)


def test_text_files_stream_too(tmp_path):
    points, normals = sphere(3001)
    path = tmp_path / "sphere.xyz"
    np.savetxt(path, np.hstack([points, normals]), fmt="%.9g")
    cam = cameras()[:1]
    read = pointvis.read(str(path))
    expected = pointvis.visible(read["positions"], cam[0], normals=read["normals"], mode="pixel")
    np.testing.assert_array_equal(pointvis.visible_file(str(path), cam, mode="pixel", chunk_points=500)[0], expected)


def test_errors_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="absent.ply"):
        pointvis.visible_file(str(tmp_path / "absent.ply"), cameras())
    points, _ = sphere(100)
    path = str(tmp_path / "s.ply")
    pointvis.write(path, points)
    with pytest.raises(TypeError, match=r"cameras\[1\]"):
        pointvis.visible_file(path, [cameras()[0], "camera"])
    with pytest.raises(ValueError, match="mode"):
        pointvis.visible_file(path, cameras(), mode="sideways")
    assert pointvis.visible_file(path, []).shape == (0, 100)
