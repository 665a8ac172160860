# Colouring from photos, in a closed loop: a coloured synthetic scene (a red box in front of a
# grey-blue wall, points with normals) is photographed with pointvis.render from known cameras,
# the photos are written as PNG with a COLMAP text model beside them, and a grey copy of the cloud
# is coloured back with pointvis.colorize_colmap (and pointvis.colorize from memory). The truth is
# known by construction: each point's colour, and by ray casting which wall points the box hides.
# Run by ctest (python_tests), which puts the built module on PYTHONPATH.
import os
import struct
import sys
import zlib

import numpy as np
import pytest

import pointvis

# The COLMAP text writer of examples/, which colorize_demo.py uses too (so the demo's model is the
# one these tests read back).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, "examples"))
from colmap_text import write_colmap_model  # noqa: E402

WALL_RGB = np.array([70, 110, 160], dtype=np.uint8)   # grey-blue
BOX_RGB = np.array([200, 30, 30], dtype=np.uint8)     # red
GREY = np.array([128, 128, 128], dtype=np.uint8)
BOX_LO = np.array([-0.3, -0.3, 0.4])
BOX_HI = np.array([0.3, 0.3, 1.0])
W, H = 160, 120
EYES = [(-0.5, 0.3, 3.0), (0.5, 0.3, 3.0), (0.0, -0.4, 3.0), (0.3, 0.5, 2.8)]
TARGET = (0.0, 0.0, 0.4)


def scene(spacing=0.02):
    """Wall z = 0 over x in [-2.5, 2.5], y in [-2, 2] (normals +z), and the six faces of the box
    BOX_LO..BOX_HI (outward normals). Returns positions, normals (float32), colours (uint8),
    and a bool array marking the wall points."""
    xs = np.arange(-2.5, 2.5 + 1e-9, spacing)
    ys = np.arange(-2.0, 2.0 + 1e-9, spacing)
    gx, gy = np.meshgrid(xs, ys)
    wall = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    wall_n = np.tile([0.0, 0.0, 1.0], (len(wall), 1))
    faces, face_n = [], []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        ua = np.arange(BOX_LO[a] + spacing / 2, BOX_HI[a], spacing)
        ub = np.arange(BOX_LO[b] + spacing / 2, BOX_HI[b], spacing)
        ga, gb = np.meshgrid(ua, ub)
        for side, value in ((-1.0, BOX_LO[axis]), (1.0, BOX_HI[axis])):
            f = np.zeros((ga.size, 3))
            f[:, a], f[:, b], f[:, axis] = ga.ravel(), gb.ravel(), value
            n = np.zeros((ga.size, 3))
            n[:, axis] = side
            faces.append(f)
            face_n.append(n)
    box = np.concatenate(faces)
    positions = np.concatenate([wall, box]).astype(np.float32)
    normals = np.concatenate([wall_n, np.concatenate(face_n)]).astype(np.float32)
    is_wall = np.zeros(len(positions), dtype=bool)
    is_wall[: len(wall)] = True
    colors = np.where(is_wall[:, None], WALL_RGB, BOX_RGB).astype(np.uint8)
    return positions, normals, colors, is_wall


def cameras():
    return [pointvis.Camera(width=W, height=H, eye=list(e), target=list(TARGET), up=[0, 1, 0], fov_y_deg=50)
            for e in EYES]


def segment_hits_box(p, eye, lo, hi):
    """Per row of p: whether the segment from p to eye passes through the box lo..hi (slab test)."""
    d = np.asarray(eye)[None, :] - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo[None, :] - p) / d
        t2 = (hi[None, :] - p) / d
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    return (tmax >= np.maximum(tmin, 0.0)) & (tmin <= 1.0)


def png_bytes(image):
    """A minimal PNG encoder (8-bit RGB, filter 0 on every row): the photos the library reads are
    not the library's own writing (pointvis.write_image), and the test needs no imaging library."""
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


@pytest.fixture(scope="module")
def photographed(tmp_path_factory):
    """The scene, its cameras, the rendered photos (in memory and as PNG files under images/),
    and the COLMAP model under sparse/0 of the project folder."""
    root = tmp_path_factory.mktemp("colmap_project")
    positions, normals, colors, is_wall = scene()
    cams = cameras()
    photos = [pointvis.render(positions, c, normals=normals, colors=colors, splat=3, shading=False,
                              background=(255, 255, 255)) for c in cams]
    names = [f"views/photo_{i}.png" for i in range(len(cams))]
    os.makedirs(root / "images" / "views")
    for name, photo in zip(names, photos):
        (root / "images" / name).write_bytes(png_bytes(photo))
    os.makedirs(root / "sparse" / "0")
    write_colmap_model(str(root / "sparse" / "0"), cams, names)
    return dict(root=root, positions=positions, normals=normals, colors=colors, is_wall=is_wall, cams=cams,
                photos=photos, names=names)


def mean_abs_error(got, truth):
    return float(np.abs(got.astype(int) - truth.astype(int)).mean())


def check_colours(result, s, label):
    """Visible wall and box points take their true colour; wall points the box hides from every
    camera are never red. Returns the measured errors (printed with -s)."""
    p, is_wall = s["positions"], s["is_wall"]
    coloured = result["coloured"]
    assert coloured.dtype == np.bool_ and coloured.shape == (len(p),)
    assert result["colors"].dtype == np.uint8 and result["colors"].shape == (len(p), 3)
    assert result["views"].dtype == np.uint16 and result["views"].shape == (len(p),)
    assert np.array_equal(coloured, result["views"] > 0)
    # Uncoloured points keep their own (grey) colour.
    assert np.all(result["colors"][~coloured] == GREY)

    # Wall points the box hides from every camera (a slightly grown box, so the set is robust).
    grow = 0.03
    wall_p = p.astype(float)
    hidden_all = is_wall & np.all([segment_hits_box(wall_p, e, BOX_LO - grow, BOX_HI + grow) for e in EYES], axis=0)
    assert hidden_all.sum() > 50, "the scene should hide some of the wall from every camera"
    assert not np.any(coloured[hidden_all]), "a wall point hidden from every camera was coloured"
    c = result["colors"].astype(int)
    red = (c[:, 0] - np.maximum(c[:, 1], c[:, 2])) > 60
    assert not np.any(red[hidden_all])

    # Wall points seen unobstructed by at least one camera (a grown box again), in the middle of
    # the frames: nearly all coloured, with their true colour.
    seen_clear = is_wall & np.any([~segment_hits_box(wall_p, e, BOX_LO - grow, BOX_HI + grow) for e in EYES], axis=0)
    central = (np.abs(wall_p[:, 0]) < 0.9) & (np.abs(wall_p[:, 1]) < 0.7)
    wall_check = seen_clear & central
    assert coloured[wall_check].mean() > 0.97
    wall_err = mean_abs_error(result["colors"][wall_check & coloured], WALL_RGB[None, :])
    box_front = ~is_wall & (p[:, 2] > BOX_HI[2] - 1e-4)
    assert coloured[box_front].mean() > 0.97
    box_coloured = ~is_wall & coloured
    box_err = mean_abs_error(result["colors"][box_coloured], BOX_RGB[None, :])
    # The wall is never red anywhere it was coloured (no bleeding of the box onto it).
    wall_red = is_wall & coloured & red
    print(f"\n{label}: wall mean abs error {wall_err:.2f} levels over {int((wall_check & coloured).sum())} points, "
          f"box {box_err:.2f} over {int(box_coloured.sum())}, {int(hidden_all.sum())} wall points hidden from all "
          f"cameras (none coloured), {int(wall_red.sum())} coloured wall points red")
    assert wall_err < 6
    assert box_err < 6
    assert wall_red.sum() <= 0.002 * is_wall.sum()
    return wall_err, box_err


def test_colorize_colmap_closed_loop(photographed):
    s = photographed
    grey = np.tile(GREY, (len(s["positions"]), 1))
    result = pointvis.colorize_colmap(s["positions"], str(s["root"]), str(s["root"] / "images"), normals=s["normals"],
                                      colors=grey)
    check_colours(result, s, "colorize_colmap, given normals")
    assert [v["name"] for v in result["per_view"]] == s["names"]
    assert all(v["coloured"] > 0 and not v["skipped"] for v in result["per_view"])


def test_colorize_colmap_estimated_normals(photographed):
    # estimate_normals (consistent_outward) turns this wall's normals away from the cameras (the
    # box centre pulls the vote); colorize therefore uses estimated normals for the weight only,
    # without back-point removal, or the whole wall would go uncoloured.
    s = photographed
    estimated = pointvis.estimate_normals(s["positions"])
    assert (estimated[s["is_wall"], 2] < 0).mean() > 0.9
    grey = np.tile(GREY, (len(s["positions"]), 1))
    result = pointvis.colorize_colmap(s["positions"], str(s["root"] / "sparse" / "0"), str(s["root"] / "images"),
                                      colors=grey)
    check_colours(result, s, "colorize_colmap, estimated normals")


def test_colorize_in_memory_matches_colmap(photographed):
    s = photographed
    grey = np.tile(GREY, (len(s["positions"]), 1))
    mem = pointvis.colorize(s["positions"], s["cams"], s["photos"], normals=s["normals"], colors=grey)
    check_colours(mem, s, "colorize, in memory")
    # The COLMAP cameras are the same cameras (to rounding of the quaternion), the PNGs the same pixels.
    model = pointvis.colorize_colmap(s["positions"], str(s["root"]), str(s["root"] / "images"), normals=s["normals"],
                                     colors=grey)
    assert (mem["coloured"] != model["coloured"]).mean() < 0.001
    both = mem["coloured"] & model["coloured"]
    assert np.abs(mem["colors"][both].astype(int) - model["colors"][both].astype(int)).max() <= 2
    assert len(mem["per_view"]) == len(s["cams"])


def test_colorize_without_colors_paints_unseen(photographed):
    s = photographed
    r = pointvis.colorize(s["positions"], s["cams"][:1], s["photos"][:1], normals=s["normals"],
                          unseen_color=(1, 2, 3))
    assert np.all(r["colors"][~r["coloured"]] == [1, 2, 3])
    assert r["coloured"].any()
    none = pointvis.colorize(s["positions"], [], [])
    assert not none["coloured"].any() and np.all(none["colors"] == [255, 0, 255])


def test_colorize_argument_errors(photographed):
    s = photographed
    p, cams, photos = s["positions"], s["cams"], s["photos"]
    with pytest.raises(ValueError, match="2 cameras and 1 images"):
        pointvis.colorize(p, cams[:2], photos[:1])
    with pytest.raises(ValueError, match=r"images\[1\]: expected shape \(120, 160, 3\).*got \(120, 150, 3\)"):
        pointvis.colorize(p, cams[:2], [photos[0], photos[1][:, :150]])
    with pytest.raises(ValueError, match=r"images\[0\]: expected shape \(H, W, 3\), got \(120, 160\)"):
        pointvis.colorize(p, cams[:1], [photos[0][:, :, 0]])
    with pytest.raises(ValueError, match=r"images\[0\]: expected dtype uint8"):
        pointvis.colorize(p, cams[:1], [photos[0].astype(np.float32) / 255])
    with pytest.raises(TypeError, match=r"cameras\[0\]"):
        pointvis.colorize(p, ["not a camera"], photos[:1])
    with pytest.raises(ValueError, match=r"points: expected shape \(N, 3\)"):
        pointvis.colorize(p[:, :2], cams[:1], photos[:1])
    with pytest.raises(ValueError, match="normals: expected"):
        pointvis.colorize(p, cams[:1], photos[:1], normals=s["normals"][:10])
    with pytest.raises(ValueError, match="colors: expected"):
        pointvis.colorize(p, cams[:1], photos[:1], colors=s["colors"][:10])
    with pytest.raises(ValueError, match="margin|occlusion"):
        pointvis.colorize(p, cams[:1], photos[:1], margin=100)


def test_colorize_colmap_missing_and_resized_photos(photographed, tmp_path):
    s = photographed
    images = tmp_path / "images"
    os.makedirs(images / "views")
    for name, photo in zip(s["names"][:-1], s["photos"][:-1]):
        (images / name).write_bytes(png_bytes(photo))
    p = s["positions"]
    with pytest.raises(ValueError, match="photo_3.png"):
        pointvis.colorize_colmap(p, str(s["root"]), str(images), normals=s["normals"])
    r = pointvis.colorize_colmap(p, str(s["root"]), str(images), normals=s["normals"], skip_missing=True)
    assert [v["skipped"] for v in r["per_view"]] == [False, False, False, True]
    assert any("skipped image 4" in w for w in r["warnings"])
    (images / s["names"][-1]).write_bytes(png_bytes(s["photos"][-1][:100]))
    with pytest.raises(ValueError, match=r"is 160x100 pixels; expected 160x120 as camera 4"):
        pointvis.colorize_colmap(p, str(s["root"]), str(images), normals=s["normals"])
    with pytest.raises(ValueError, match="not a folder"):
        pointvis.colorize_colmap(p, str(s["root"]), str(tmp_path / "nowhere"))
    with pytest.raises(ValueError, match="cameras.txt"):
        pointvis.colorize_colmap(p, str(tmp_path), str(images))


def test_read_colmap_returns_the_written_cameras(photographed):
    s = photographed
    entries = pointvis.read_colmap(str(s["root"]))  # the project folder: sparse/0 is found
    assert [e["name"] for e in entries] == s["names"]
    assert [e["image_id"] for e in entries] == [1, 2, 3, 4]
    assert [e["camera_id"] for e in entries] == [1, 2, 3, 4]
    assert all(e["model"] == "PINHOLE" for e in entries)
    for e, c in zip(entries, s["cams"]):
        cam = e["camera"]
        assert isinstance(cam, pointvis.Camera)
        assert (cam.width, cam.height) == (c.width, c.height)
        assert (cam.fx, cam.fy, cam.cx, cam.cy) == pytest.approx((c.fx, c.fy, c.cx, c.cy))
        np.testing.assert_allclose(cam.world_to_camera, c.world_to_camera, atol=1e-9)
        np.testing.assert_allclose(cam.eye, c.eye, atol=1e-9)


def test_read_colmap_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="cameras.txt"):
        pointvis.read_colmap(str(tmp_path))
    (tmp_path / "cameras.txt").write_text("1 FISHEYE_X 10 10 1 2 3\n")
    (tmp_path / "images.txt").write_text("")
    with pytest.raises(ValueError, match="FISHEYE_X"):
        pointvis.read_colmap(str(tmp_path))


@pytest.mark.parametrize("ext", ["ply", "xyz"])
def test_write_round_trip(tmp_path, ext):
    positions, normals, colors, _ = scene(spacing=0.2)
    path = str(tmp_path / f"cloud.{ext}")
    pointvis.write(path, positions, normals=normals, colors=colors)
    back = pointvis.read(path)
    np.testing.assert_array_equal(back["positions"], positions)
    np.testing.assert_array_equal(back["normals"], normals)
    np.testing.assert_array_equal(back["colors"], colors)
    assert sorted(os.listdir(tmp_path)) == [f"cloud.{ext}"]  # no temporary file left beside it


def test_write_positions_only_and_errors(tmp_path):
    positions = np.random.default_rng(1).random((50, 3)).astype(np.float32)
    path = str(tmp_path / "p.ply")
    pointvis.write(path, positions.astype(np.float64))
    back = pointvis.read(path)
    np.testing.assert_array_equal(back["positions"], positions)
    assert back["normals"] is None and back["colors"] is None
    with pytest.raises(ValueError, match="colors: expected"):
        pointvis.write(path, positions, colors=np.zeros((3, 3), np.uint8))
    (tmp_path / "a_file").write_text("x")  # missing folders are made, but not where a file is
    with pytest.raises(OSError):
        pointvis.write(str(tmp_path / "a_file" / "dir" / "p.ply"), positions)
    pointvis.write(str(tmp_path / "new" / "dir" / "p.ply"), positions)
    assert len(pointvis.read(str(tmp_path / "new" / "dir" / "p.ply"))["positions"]) == len(positions)


def test_colorized_cloud_ends_in_a_file(photographed, tmp_path):
    s = photographed
    r = pointvis.colorize_colmap(s["positions"], str(s["root"]), str(s["root"] / "images"), normals=s["normals"])
    out = str(tmp_path / "coloured.ply")
    pointvis.write(out, s["positions"], normals=s["normals"], colors=r["colors"])
    np.testing.assert_array_equal(pointvis.read(out)["colors"], r["colors"])
