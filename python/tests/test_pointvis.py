# Tests of the Python module against answers known by construction: cameras whose intrinsics
# follow from the field of view, a sphere whose visible half follows from its normals.
# Run by ctest (python_tests), which puts the built module on PYTHONPATH.
import json
import math
import os

import numpy as np
import pytest

import pointvis

DATA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data")
EYE = np.array([0.0, 0.0, 3.0])


def sphere(n=20000, radius=1.0):
    """Fibonacci points on a sphere at the origin, with outward unit normals (float32)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    normals = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1).astype(np.float32)
    return (normals * radius).astype(np.float32), normals


def front_camera(size=64, fov=60.0):
    return pointvis.Camera(width=size, height=size, eye=EYE.tolist(), target=[0, 0, 0], up=[0, 1, 0],
                           fov_y_deg=fov)


# ---- Camera -------------------------------------------------------------------------------------
def test_look_at_camera_intrinsics_follow_from_fov():
    cam = pointvis.Camera(width=64, height=64, eye=np.array([0.0, 0, 3]), target=[0, 0, 0], fov_y_deg=np.float64(90))
    # fy = (height / 2) / tan(fov / 2) = 32 / tan(45 deg); square pixels; centred principal point.
    assert cam.width == 64 and cam.height == 64
    assert cam.fy == pytest.approx(32.0)
    assert cam.fx == pytest.approx(32.0)
    assert (cam.cx, cam.cy) == pytest.approx((32.0, 32.0))
    np.testing.assert_allclose(cam.eye, [0, 0, 3], atol=1e-12)
    # OpenCV frame looking down -z world with +y world up: x_cam = x, y_cam = -y, z_cam = 3 - z.
    expected = np.array([[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 3], [0, 0, 0, 1]], dtype=float)
    assert cam.world_to_camera.dtype == np.float64 and cam.world_to_camera.shape == (4, 4)
    np.testing.assert_allclose(cam.world_to_camera, expected, atol=1e-12)


def test_intrinsics_camera_keeps_values_and_accepts_numpy():
    w2c = np.eye(4)
    w2c[:3, 3] = [1.0, 2.0, 3.0]
    cam = pointvis.Camera(width=80, height=60, fx=50, fy=55, cx=40.5, cy=30.5, world_to_camera=w2c)
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (50, 55, 40.5, 30.5)
    np.testing.assert_allclose(cam.world_to_camera, w2c)
    np.testing.assert_allclose(cam.eye, [-1, -2, -3])  # -R^T t with R = I


def test_missing_key_raises_value_error_naming_it():
    with pytest.raises(ValueError, match="height"):
        pointvis.Camera(width=64, eye=[0, 0, 3], target=[0, 0, 0])
    with pytest.raises(ValueError, match="fy"):
        pointvis.Camera(width=64, height=64, fx=50, cx=32, cy=32, world_to_camera=np.eye(4))


def test_bad_value_raises_value_error():
    with pytest.raises(ValueError):
        pointvis.Camera(width=64, height=64, eye=[0, 0, 0], target=[0, 0, 0])  # eye == target


def test_from_json_round_trips_to_json(tmp_path):
    cam = front_camera()
    path = tmp_path / "camera.json"
    path.write_text(cam.to_json())
    again = pointvis.Camera.from_json(str(path))
    assert (again.width, again.height) == (cam.width, cam.height)
    assert (again.fx, again.fy, again.cx, again.cy) == pytest.approx((cam.fx, cam.fy, cam.cx, cam.cy))
    np.testing.assert_allclose(again.world_to_camera, cam.world_to_camera, atol=1e-12)
    # The keyword form and the file form are the same rules: the file's keys as keywords.
    keys = json.loads(cam.to_json())
    np.testing.assert_allclose(pointvis.Camera(**keys).world_to_camera, cam.world_to_camera, atol=1e-12)


# ---- visible ------------------------------------------------------------------------------------
def test_surface_mode_sees_the_front_and_never_the_back():
    points, normals = sphere()
    seen = pointvis.visible(points, front_camera(), normals=normals)
    assert seen.dtype == np.bool_ and seen.shape == (len(points),)
    facing = np.einsum("ij,ij->i", EYE - points, normals)
    assert not np.any(seen[facing < 0])
    # Points facing the eye well away from the silhouette: cos(angle) to the eye ray > 0.3.
    cosine = facing / np.linalg.norm(EYE - points, axis=1)
    clearly_front = cosine > 0.3
    assert seen[clearly_front].mean() > 0.95


def test_pixel_mode_gives_at_most_one_point_per_pixel():
    points, normals = sphere()
    cam = front_camera()
    seen = pointvis.visible(points, cam, normals=normals, mode="pixel")
    assert 0 < seen.sum() <= cam.width * cam.height
    w2c = cam.world_to_camera
    p = points[seen].astype(np.float64) @ w2c[:3, :3].T + w2c[:3, 3]
    u = cam.fx * p[:, 0] / p[:, 2] + cam.cx
    v = cam.fy * p[:, 1] / p[:, 2] + cam.cy
    # Leave out points so near a pixel edge that float rounding could put them on either side.
    clear = (np.abs(u - np.round(u)) > 1e-3) & (np.abs(v - np.round(v)) > 1e-3)
    pixel = np.floor(v[clear]).astype(int) * cam.width + np.floor(u[clear]).astype(int)
    assert len(np.unique(pixel)) == len(pixel)
    # Surface mode keeps every pixel winner and adds the points just behind it.
    assert pointvis.visible(points, cam, normals=normals).sum() > seen.sum()


def test_shape_errors_name_the_argument_and_shape():
    points, normals = sphere(100)
    cam = front_camera()
    with pytest.raises(ValueError, match=r"points.*\(100, 2\)"):
        pointvis.visible(points[:, :2], cam)
    with pytest.raises(ValueError, match=r"points.*\(300,\)"):
        pointvis.visible(points.reshape(-1), cam)
    with pytest.raises(ValueError, match=r"normals.*100.*\(99, 3\)"):
        pointvis.visible(points, cam, normals=normals[:99])
    with pytest.raises(ValueError, match="mode"):
        pointvis.visible(points, cam, mode="sideways")


def test_other_dtypes_and_layouts_are_converted():
    points, normals = sphere(5000)
    cam = front_camera()
    expected = pointvis.visible(points, cam, normals=normals)
    np.testing.assert_array_equal(pointvis.visible(points.astype(np.float64), cam, normals=normals), expected)
    np.testing.assert_array_equal(pointvis.visible(np.asfortranarray(points), cam, normals=normals), expected)
    np.testing.assert_array_equal(pointvis.visible(points.tolist(), cam, normals=normals.astype(np.float64)),
                                  expected)


def test_without_normals_and_estimation_back_points_are_not_removed():
    points, normals = sphere(5000)
    cam = front_camera()
    # Stage 1 needs normals; without them the depth test alone still hides most of the back.
    seen = pointvis.visible(points, cam, mode="pixel", estimate_normals=False)
    facing = np.einsum("ij,ij->i", EYE - points, normals)
    assert seen[facing > 0].sum() > 10 * seen[facing < 0].sum()


def sparse_view():
    """2000 sphere points seen by a 256 x 256 camera: the near hemisphere covers about 19000 pixels
    (radius 3 tan(asin(1/3)) / tan(30 deg) * 128 = 78 pixels) with about 1000 points, so most
    pixels in the disk are empty and a far point projecting there wins it unless stage 1 (back
    points) removes it."""
    points, normals = sphere(2000)
    return points, normals, front_camera(size=256)


def test_without_normals_they_are_estimated_and_back_points_removed():
    points, normals, cam = sparse_view()
    z = points[:, 2]
    # On the unit sphere dot(eye - p, n) = 3 z - 1: every point with z < 0 faces away by a margin
    # (< -1) that no estimate within a few degrees of the true normal can cross.
    far, near_cap = z < 0, z > 0.5
    for mode in ("pixel", "surface"):
        estimated = pointvis.visible(points, cam, mode=mode)
        analytic = pointvis.visible(points, cam, normals=normals, mode=mode)
        assert estimated[far].sum() == 0
        assert estimated[near_cap].mean() > 0.98
        assert (estimated == analytic).mean() > 0.98
    # The old behaviour, kept with estimate_normals=False: the far hemisphere shows through the gaps.
    skipped = pointvis.visible(points, cam, mode="pixel", estimate_normals=False)
    assert skipped[far].mean() > 0.5


def test_estimated_normals_agree_with_analytic_ones_on_a_dense_sphere():
    points, normals = sphere()
    cam = front_camera()
    z = points[:, 2]
    estimated = pointvis.visible(points, cam)
    analytic = pointvis.visible(points, cam, normals=normals)
    assert estimated[z < 0].sum() == 0
    assert estimated[z > 0.5].mean() > 0.95
    assert (estimated == analytic).mean() > 0.98


def test_normals_none_is_the_same_as_estimate_normals_of_the_points():
    points, _, cam = sparse_view()
    # On a clean sphere the estimate turned for the view is estimate_normals' defaults (16 neighbours,
    # consistently outward): the same masks.
    given = pointvis.estimate_normals(points)
    for mode in ("pixel", "surface"):
        np.testing.assert_array_equal(pointvis.visible(points, cam, mode=mode),
                                      pointvis.visible(points, cam, normals=given, mode=mode))
    np.testing.assert_array_equal(pointvis.render(points, cam), pointvis.render(points, cam, normals=given))


def test_given_normals_are_used_rather_than_estimated():
    points, _, cam = sparse_view()
    # Every normal facing away from the eye at z = 3 (dot(eye - p, n) = z - 3 < 0): all back points.
    away = np.tile(np.array([[0, 0, -1]], dtype=np.float32), (len(points), 1))
    assert pointvis.visible(points, cam, normals=away).sum() == 0
    assert pointvis.visible(points, cam, normals=away, estimate_normals=True).sum() == 0


def test_empty_cloud_without_normals():
    cam = front_camera()
    seen = pointvis.visible(np.zeros((0, 3), dtype=np.float32), cam)
    assert seen.shape == (0,)
    image = pointvis.render(np.zeros((0, 3), dtype=np.float32), cam, background=(1, 2, 3))
    assert np.all(image == np.array([1, 2, 3], dtype=np.uint8))


# ---- the fast path: visible() is compute_visible_mask -------------------------------------------
def two_planes(spacing=0.01, hole=0.25, seed=5):
    """A front square [-1, 1]^2 at z = 0 with a square hole |x|, |y| < `hole`, and a back square
    [-1, 1]^2 at z = -1, both facing +z (normals given), on jittered grids of `spacing`. Seen from
    (0, 0, 3) the back plane (at distance 4, half-extent 1 -> tan 0.25) lies wholly behind the front
    one (tan 1/3), except where the hole (tan hole / 3) lets it through: back points with
    max(|x|, |y|) < 4 / 3 * hole."""
    rng = np.random.default_rng(seed)
    g = np.arange(-1.0, 1.0 + 1e-9, spacing)
    xs, ys = np.meshgrid(g, g)
    xy = np.stack([xs.ravel(), ys.ravel()], axis=1)
    xy = np.clip(xy + rng.uniform(-0.3, 0.3, xy.shape) * spacing, -1.0, 1.0)
    front = xy[np.maximum(np.abs(xy[:, 0]), np.abs(xy[:, 1])) >= hole]
    points = np.concatenate([np.c_[front, np.zeros(len(front))], np.c_[xy, -np.ones(len(xy))]]).astype(np.float32)
    normals = np.tile(np.array([[0, 0, 1]], dtype=np.float32), (len(points), 1))
    return points, normals, len(front)


def plane_camera(size=128, eye=(0.0, 0.0, 3.0), target=(0, 0, 0), **keys):
    return pointvis.Camera(width=size, height=size, eye=list(eye), target=list(target), fov_y_deg=60, **keys)


SPHERE_CAMERAS = [
    dict(width=64, height=64, eye=[0, 0, 3], target=[0, 0, 0], fov_y_deg=60),
    dict(width=320, height=240, eye=[2.0, 1.0, 2.0], target=[0, 0, 0], fov_y_deg=40),
    dict(width=256, height=256, eye=[0.2, -1.4, 0.3], target=[0, 0, 0], fov_y_deg=70),   # close-up: sparse on screen
    dict(width=200, height=100, eye=[-3, 0.5, 0], target=[0, 0.5, 0], fov_y_deg=30),     # sphere partly off-image
    dict(width=128, height=128, eye=[0, 0, 4], target=[0, 0, 0], projection="orthographic", ortho_height=2.5),
]


@pytest.mark.parametrize("keys", SPHERE_CAMERAS)
@pytest.mark.parametrize("mode", ["surface", "pixel"])
def test_fast_visible_equals_compute_visibility_on_a_sphere(keys, mode):
    points, normals = sphere()
    cam = pointvis.Camera(**keys)
    for given, estimate in ((normals, True), (None, True), (None, False)):
        for k in (20.0, 5.0):
            fast = pointvis.visible(points, cam, normals=given, mode=mode, k=k, estimate_normals=estimate)
            reference = pointvis._visible_reference(points, cam, normals=given, mode=mode, k=k,
                                                    estimate_normals=estimate)
            np.testing.assert_array_equal(fast, reference)


def test_fast_visible_on_a_sphere_sees_the_front_half():
    points, normals = sphere()
    cam = front_camera()
    z = points[:, 2]
    for mode in ("surface", "pixel"):
        seen = pointvis.visible(points, cam, normals=normals, mode=mode)
        assert seen[z < 1.0 / 3.0].sum() == 0  # the eye at z = 3 sees the cap z > 1/3 of the unit sphere
    assert pointvis.visible(points, cam, normals=normals)[z > 0.5].mean() > 0.95


@pytest.mark.parametrize("eye", [(0.0, 0.0, 3.0), (0.05, -0.03, 3.0), (0.0, 0.0, 2.5)])
def test_two_planes_front_visible_back_hidden_except_through_the_hole(eye):
    points, normals, n_front = two_planes()
    cam = plane_camera(eye=eye, target=(eye[0], eye[1], 0.0))
    x, y = points[:, 0], points[:, 1]
    front, back = np.arange(len(points)) < n_front, np.arange(len(points)) >= n_front
    radius = np.maximum(np.abs(x), np.abs(y))
    through = 4.0 / 3.0 * 0.25  # tan of the hole seen from z = 3, at the back plane's distance 4
    for given in (normals, None):
        surface = pointvis.visible(points, cam, normals=given, mode="surface", estimate_normals=False)
        pixel = pointvis.visible(points, cam, normals=given, mode="pixel", estimate_normals=False)
        for mode, seen in (("surface", surface), ("pixel", pixel)):
            np.testing.assert_array_equal(
                seen, pointvis._visible_reference(points, cam, normals=given, mode=mode, estimate_normals=False))
            # Behind the front plane, well away from the hole's rim: hidden.
            assert seen[back & (radius > 1.3 * through)].sum() == 0
        if eye == (0.0, 0.0, 3.0):
            assert surface[front].all()  # every point of the front surface
            # Through the hole, away from its rim (where the window filter hides the far side of the jump).
            assert surface[back & (radius < 0.8 * through)].mean() > 0.99
            assert pixel[back & (radius < 0.8 * through)].sum() > 0
        # Pixel mode: one point per covered pixel; the front plane covers far more pixels than the hole.
        assert 0 < pixel.sum() <= cam.width * cam.height
        assert pixel[front].sum() > 5 * pixel[back].sum()


def test_threads_do_not_change_the_mask():
    points, normals = sphere(200000)  # well over the library's per-thread grain (8192 points)
    rng = np.random.default_rng(3)
    points = points + rng.normal(0, 0.002, points.shape).astype(np.float32)
    for keys in SPHERE_CAMERAS[:3]:
        cam = pointvis.Camera(**keys)
        for mode in ("surface", "pixel"):
            one = pointvis.visible(points, cam, normals=normals, mode=mode, threads=1)
            np.testing.assert_array_equal(pointvis.visible(points, cam, normals=normals, mode=mode, threads=2), one)
            np.testing.assert_array_equal(pointvis.visible(points, cam, normals=normals, mode=mode, threads=0), one)
    planes, plane_normals, _ = two_planes(spacing=0.005)
    cam = plane_camera(size=512)
    for mode in ("surface", "pixel"):
        np.testing.assert_array_equal(pointvis.visible(planes, cam, normals=plane_normals, mode=mode, threads=1),
                                      pointvis.visible(planes, cam, normals=plane_normals, mode=mode, threads=2))


def test_threads_must_not_be_negative():
    points, normals = sphere(100)
    with pytest.raises(ValueError, match="threads"):
        pointvis.visible(points, front_camera(), normals=normals, threads=-1)


def test_visible_from_several_python_threads_at_once():
    from concurrent.futures import ThreadPoolExecutor
    points, normals = sphere(50000)
    cams = [pointvis.Camera(**keys) for keys in SPHERE_CAMERAS]
    expected = [pointvis.visible(points, c, normals=normals, threads=1) for c in cams]
    with ThreadPoolExecutor(max_workers=4) as pool:
        got = list(pool.map(lambda c: pointvis.visible(points, c, normals=normals, threads=1), cams * 3))
    for i, mask in enumerate(got):
        np.testing.assert_array_equal(mask, expected[i % len(cams)])


def test_point_spacing_given_is_the_estimate_and_makes_order_irrelevant():
    points, normals = sphere(20000)
    spacing = pointvis.estimate_point_spacing(points)
    # Fibonacci points on the unit sphere: about sqrt(4 pi / n) apart (hexagonal packing, a bit less).
    assert 0.5 * math.sqrt(4 * math.pi / len(points)) < spacing < 1.5 * math.sqrt(4 * math.pi / len(points))
    assert pointvis.estimate_point_spacing(points[:1]) == 0.0
    for keys in SPHERE_CAMERAS[:3]:
        cam = pointvis.Camera(**keys)
        seen = pointvis.visible(points, cam, normals=normals)
        np.testing.assert_array_equal(pointvis.visible(points, cam, normals=normals, point_spacing=spacing), seen)
        np.testing.assert_array_equal(
            pointvis._visible_reference(points, cam, normals=normals, point_spacing=spacing), seen)
        # With the spacing given, surface mode does not depend on the order of the points.
        order = pointvis.spatial_order(points)
        reordered = pointvis.visible(points[order], cam, normals=normals[order], point_spacing=spacing)
        np.testing.assert_array_equal(reordered, seen[order])
    with pytest.raises(ValueError, match="point_spacing"):
        pointvis.visible(points, front_camera(), normals=normals, point_spacing=-1.0)


def test_visible_views_rows_are_each_cameras_own_visible_mask():
    # Without normals (estimated once for the batch, turned per view), with them, and on a noisy
    # sphere whose estimate moves the points onto their surface: each row is what visible() gives
    # that camera alone, in both modes; packed rows are the same bits.
    clean, normals = sphere(20000)
    rng = np.random.default_rng(7)
    noisy = clean + rng.normal(0, 0.04, clean.shape).astype(np.float32)
    cams = [pointvis.Camera(**keys) for keys in SPHERE_CAMERAS]
    for points, given in ((clean, None), (clean, normals), (noisy, None)):
        for mode in ("surface", "pixel"):
            rows = pointvis.visible_views(points, cams, normals=given, mode=mode)
            assert rows.shape == (len(cams), len(points)) and rows.dtype == np.bool_
            for c, cam in enumerate(cams):
                np.testing.assert_array_equal(rows[c], pointvis.visible(points, cam, normals=given, mode=mode))
            assert 0 < rows.sum() < rows.size
            bits = pointvis.visible_views(points, cams, normals=given, mode=mode, packed=True)
            assert bits.shape == (len(cams), (len(points) + 7) // 8) and bits.dtype == np.uint8
            np.testing.assert_array_equal(bits, np.packbits(rows, axis=1, bitorder="little"))


def test_a_noisy_cloud_with_normals_is_measured_unless_measure_noise_is_false():
    # Noise of 0.04 along the exact normals of a sphere of 20,000 points: several spacings, so
    # surface mode measures the cloud as one without normals; measure_noise=False takes it as given.
    # A clean cloud is taken as given either way.
    clean, normals = sphere(20000)
    rng = np.random.default_rng(7)
    noisy = clean + (rng.normal(0, 0.04, len(clean))[:, None] * normals).astype(np.float32)
    cam = front_camera(128)
    measured = pointvis.visible(noisy, cam, normals=normals)
    given = pointvis.visible(noisy, cam, normals=normals, measure_noise=False)
    assert (measured != given).sum() > 100
    # The noisy front layer: taken as given, more of it is hidden behind itself (0.947 against 0.954
    # measured at this size).
    front = clean[:, 2] > 0.3
    assert measured[front].mean() > given[front].mean()
    np.testing.assert_array_equal(
        pointvis.visible_views(noisy, [cam], normals=normals, measure_noise=False)[0], given)
    np.testing.assert_array_equal(pointvis.visible(clean, cam, normals=normals),
                                  pointvis.visible(clean, cam, normals=normals, measure_noise=False))


def two_scanned_sheets():
    # Two sheets in the plane z = 0, no normals: the first (x in [0, 1]) measured from above, the
    # second (x in [1.5, 2.5]) from below. A scan holds only the side its sensor saw.
    rng = np.random.default_rng(7)
    g = (np.arange(60) + 0.5) / 60
    x, y = np.meshgrid(g, g, indexing="ij")
    sheet = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    points = np.concatenate([sheet, sheet + [1.5, 0, 0]]).astype(np.float32)
    points[:, :2] += rng.uniform(-0.004, 0.004, (len(points), 2)).astype(np.float32)
    sensors = np.array([[0.5, 0.5, 2.0], [2.0, 0.5, -2.0]])
    of_point = np.repeat([0, 1], len(sheet))
    return points, sensors, of_point


def test_visible_with_sensors_hides_the_sheet_seen_from_behind():
    points, sensors, of_point = two_scanned_sheets()
    above = pointvis.Camera(width=256, height=256, eye=[1.25, 0.5, 4], target=[1.25, 0.5, 0])
    below = pointvis.Camera(width=256, height=256, eye=[1.25, 0.5, -4], target=[1.25, 0.5, 0])
    a, b = slice(0, 3600), slice(3600, 7200)
    seen = pointvis.visible(points, above, sensors=sensors, sensor_of_point=of_point)
    assert seen[a].mean() >= 0.99 and not seen[b].any()
    # The votes of one view turn both sheets toward it: they cannot know which side was measured.
    voted = pointvis.visible(points, above)
    assert voted[a].mean() >= 0.99 and voted[b].mean() >= 0.99
    rows = pointvis.visible_views(points, [above, below], sensors=sensors, sensor_of_point=of_point)
    np.testing.assert_array_equal(rows[0], seen)
    assert not rows[1][a].any() and rows[1][b].mean() >= 0.99
    # One sensor needs no sensor_of_point: both sheets measured from below, seen from above.
    assert not pointvis.visible(points, above, sensors=[[1.25, 0.5, -3]]).any()


def test_visible_checks_its_sensors():
    points, sensors, of_point = two_scanned_sheets()
    cam = pointvis.Camera(width=64, height=64, eye=[1.25, 0.5, 4], target=[1.25, 0.5, 0])
    with pytest.raises(ValueError, match="sensor_of_point: 2 sensors given"):
        pointvis.visible(points, cam, sensors=sensors)
    with pytest.raises(ValueError, match=r"sensor_of_point\[3600\] = 2: expected 0 to 1"):
        pointvis.visible(points, cam, sensors=sensors, sensor_of_point=np.where(of_point == 1, 2, 0))
    with pytest.raises(TypeError, match="integers"):
        pointvis.visible(points, cam, sensors=sensors, sensor_of_point=of_point.astype(float))
    with pytest.raises(ValueError, match=r"expected shape \(7200,\)"):
        pointvis.visible(points, cam, sensors=sensors, sensor_of_point=of_point[:10])
    with pytest.raises(ValueError, match="give sensors"):
        pointvis.visible(points, cam, sensor_of_point=of_point)
    with pytest.raises(ValueError, match="normals= were given"):
        pointvis.visible(points, cam, normals=np.tile([0, 0, 1], (len(points), 1)), sensors=sensors, sensor_of_point=of_point)
    with pytest.raises(ValueError, match="estimate_normals=False"):
        pointvis.visible(points, cam, estimate_normals=False, sensors=sensors, sensor_of_point=of_point)
    with pytest.raises(ValueError, match=r"sensors\[1\]: expected three finite numbers"):
        pointvis.visible(points, cam, sensors=[[0, 0, 1], [np.nan, 0, 0]], sensor_of_point=of_point)


def test_visible_views_checks_its_cameras_and_takes_none():
    points, normals = sphere(500)
    assert pointvis.visible_views(points, [], normals=normals).shape == (0, 500)
    with pytest.raises(TypeError, match=r"cameras\[1\]: expected a pointvis.Camera"):
        pointvis.visible_views(points, [front_camera(), "front"], normals=normals)
    with pytest.raises(ValueError, match="threads"):
        pointvis.visible_views(points, [front_camera()], normals=normals, threads=-1)


def test_spatial_order_is_a_locality_preserving_permutation():
    points, normals = sphere(20000)
    rng = np.random.default_rng(1)
    shuffled = points[rng.permutation(len(points))]
    order = pointvis.spatial_order(shuffled)
    assert order.dtype == np.uint32 and order.shape == (len(points),)
    np.testing.assert_array_equal(np.sort(order), np.arange(len(points)))
    step = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).mean()
    assert step(shuffled[order]) < 0.1 * step(shuffled)
    assert pointvis.spatial_order(np.zeros((0, 3), dtype=np.float32)).shape == (0,)
    # Pixel mode does not depend on the order (no spacing estimate; no exact depth ties here).
    cam = front_camera(size=128)
    seen = pointvis.visible(points, cam, normals=normals, mode="pixel")
    order = pointvis.spatial_order(points)
    reordered = pointvis.visible(points[order], cam, normals=normals[order], mode="pixel")
    np.testing.assert_array_equal(reordered, seen[order])


# ---- render -------------------------------------------------------------------------------------
def test_render_shows_the_sphere_on_the_background():
    points, normals = sphere()
    cam = front_camera()
    background = (10, 20, 30)
    image = pointvis.render(points, cam, normals=normals, background=background, splat=2)
    assert image.dtype == np.uint8 and image.shape == (cam.height, cam.width, 3)
    for y, x in [(0, 0), (0, 63), (63, 0), (63, 63)]:
        assert tuple(image[y, x]) == background
    assert tuple(image[32, 32]) != background


def test_render_without_normals_hides_the_far_side_unless_estimation_is_off():
    points, normals, cam = sparse_view()
    colors = np.where(points[:, 2:3] < 0, [[0, 0, 255]], [[255, 0, 0]]).astype(np.uint8)  # far side blue
    # One-pixel points, so the far side shows through the gaps when nothing removes it.
    estimated = pointvis.render(points, cam, colors=colors, shading=False, splat=1)
    skipped = pointvis.render(points, cam, colors=colors, shading=False, estimate_normals=False, splat=1)
    blue = np.array([0, 0, 255], dtype=np.uint8)
    assert not np.any(np.all(estimated == blue, axis=2))
    assert np.any(np.all(skipped == blue, axis=2))


def test_render_uses_point_colours_unshaded():
    points, normals = sphere()
    colors = np.tile(np.array([[200, 0, 0]], dtype=np.uint8), (len(points), 1))
    image = pointvis.render(points, front_camera(), normals=normals, colors=colors, shading=False)
    assert tuple(image[32, 32]) == (200, 0, 0)
    with pytest.raises(ValueError, match="colors"):
        pointvis.render(points, front_camera(), colors=colors[:10])


# ---- read ---------------------------------------------------------------------------------------
def test_read_spot():
    cloud = pointvis.read(os.path.join(DATA_DIR, "spot.ply"))
    positions = cloud["positions"]
    assert positions.dtype == np.float32 and positions.shape == (3225, 3)
    # spot.ply is a mesh without normals: the reader derives vertex normals.
    assert cloud["normals"] is not None and cloud["normals"].shape == (3225, 3)
    assert cloud["colors"] is None


def test_read_errors_are_value_errors_with_the_library_message(tmp_path):
    missing = str(tmp_path / "nothing_here.ply")
    with pytest.raises(ValueError, match="nothing_here.ply"):
        pointvis.read(missing)
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n")
    with pytest.raises(ValueError, match="broken.ply"):
        pointvis.read(str(broken))


# ---- estimate_normals ---------------------------------------------------------------------------
def test_estimate_normals_on_a_plane_face_the_sensor():
    xs, ys = np.meshgrid(np.linspace(-1, 1, 30), np.linspace(-1, 1, 30))
    plane = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1).astype(np.float32)
    normals = pointvis.estimate_normals(plane, sensor=(0, 0, -5))
    assert normals.dtype == np.float32 and normals.shape == plane.shape
    np.testing.assert_allclose(normals, np.tile([0, 0, -1], (len(plane), 1)), atol=1e-4)


def test_estimate_normals_with_a_malformed_sensor_is_a_value_error():
    # Issue 10, item 12: sensor=(0, 0) raised RuntimeError from the cast, saying nothing useful.
    plane = np.zeros((10, 3), dtype=np.float32)
    plane[:, 0] = np.arange(10)
    for bad in [(0, 0), (0, 0, 0, 0), "abc", (0, float("nan"), 1)]:
        with pytest.raises(ValueError, match="sensor"):
            pointvis.estimate_normals(plane, sensor=bad)


def test_georeferenced_las_meets_world_cameras_through_origin(tmp_path):
    # Issue 10, item 5: a cloud at UTM coordinates is read relative to an origin; the camera is in
    # world coordinates and visible(..., origin=) meets the two; write(..., origin=) keeps them.
    xs, ys = np.meshgrid(np.linspace(0, 10, 41), np.linspace(0, 10, 41))
    local = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 100.0)], axis=1).astype(np.float32)
    origin = (500000.0, 4000000.0, 0.0)
    path = str(tmp_path / "utm.las")
    pointvis.write(path, local, origin=origin)
    cloud = pointvis.read(path)
    world = np.asarray(cloud["origin"]) + cloud["positions"].astype(np.float64)
    np.testing.assert_allclose(world, np.asarray(origin) + local.astype(np.float64), atol=1e-3)
    camera = pointvis.Camera(width=128, height=128, eye=[500005, 4000005, 130], target=[500005, 4000005, 100],
                             fov_y_deg=60)
    seen = pointvis.visible(cloud["positions"], camera, origin=cloud["origin"])
    assert seen.sum() > 0.9 * len(local)
    # Without the origin, the world camera looks at nothing.
    assert pointvis.visible(cloud["positions"], camera).sum() == 0


def test_estimate_normals_on_a_sphere_point_outward():
    points, truth = sphere(3000)
    normals = pointvis.estimate_normals(points, k=12)
    cosine = np.einsum("ij,ij->i", normals, truth)
    assert np.all(cosine > math.cos(math.radians(5)))


def test_version():
    assert isinstance(pointvis.__version__, str) and pointvis.__version__.count(".") == 2


def test_readme_example():
    # The five lines of python/README.md, with the data path made absolute.
    import pointvis as pv
    cloud = pv.read(os.path.join(DATA_DIR, "spot.ply"))
    camera = pv.Camera(width=320, height=240, eye=[0, 0.5, 3], target=[0, 0, 0], fov_y_deg=40)
    seen = pv.visible(cloud["positions"], camera, normals=cloud["normals"])
    image = pv.render(cloud["positions"], camera, normals=cloud["normals"], splat=3)
    assert 0 < seen.sum() < len(seen) and image.shape == (240, 320, 3)


# ---- what a newcomer reaches for first ----------------------------------------------------------
def test_read_returns_every_vertex_property(tmp_path):
    path = tmp_path / "props.ply"
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     b"property float z\nproperty ushort intensity\nproperty float confidence\nend_header\n"
                     b"0 0 0 10 0.5\n1 0 0 20 0.25\n0 1 0 30 1\n")
    cloud = pointvis.read(str(path))
    props = cloud["properties"]
    assert set(props) == {"intensity", "confidence"}
    assert props["intensity"].dtype == np.uint16
    np.testing.assert_array_equal(props["intensity"], [10, 20, 30])
    np.testing.assert_allclose(props["confidence"], [0.5, 0.25, 1])
    np.testing.assert_array_equal(cloud["origin"], [0, 0, 0])


def test_camera_from_json_takes_a_dict_a_string_or_a_path(tmp_path):
    keys = {"width": 64, "height": 48, "eye": [0, 0, 3], "target": [0, 0, 0], "fov_y_deg": 50}
    from_dict = pointvis.Camera.from_json(keys)
    from_text = pointvis.Camera.from_json(json.dumps(keys))
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(keys))
    from_path = pointvis.Camera.from_json(path)  # os.PathLike
    for cam in (from_text, from_path):
        np.testing.assert_allclose(cam.world_to_camera, from_dict.world_to_camera)
        assert cam.fy == from_dict.fy and cam.width == 64
    with pytest.raises(ValueError, match="fov_y_deg"):
        pointvis.Camera.from_json({"width": 64, "height": 48, "eye": [0, 0, 3], "target": [0, 0, 0], "fovy": 50})


def test_camera_eye_alone_points_to_framing_and_framing_shows_the_whole_cloud():
    points, _ = sphere(2000)
    with pytest.raises(ValueError, match="framing"):
        pointvis.Camera(eye=[0, 0, 3])
    # An eye too close for the whole sphere: moved back along its own line.
    cam = pointvis.Camera.framing(points, eye=[0, 0, 1.5], width=100, height=80)
    assert cam.width == 100 and cam.height == 80
    # On the line from the box centre (within 1e-3 of the origin for these points) through the eye.
    assert cam.eye[2] > 1.5 and abs(cam.eye[0]) < 1e-3 and abs(cam.eye[1]) < 1e-3
    image = pointvis.render(points, cam, splat=1)
    # The sphere's outline is inside the image: its border rows and columns are background.
    white = np.all(image == 255, axis=2)
    assert white[0, :].all() and white[-1, :].all() and white[:, 0].all() and white[:, -1].all()
    assert not white.all()
    far = pointvis.Camera.framing(points, eye=[0, 0, 30])
    np.testing.assert_allclose(far.eye, [0, 0, 30], atol=1e-9)
    assert pointvis.Camera.framing(points).width == 1024


class FakeOpen3DCloud:
    """Open3D's PointCloud as far as pointvis sees it: points, normals, colors (floats in [0, 1])."""

    def __init__(self, points, normals, colors):
        self.points, self.normals, self.colors = points.astype(np.float64), normals.astype(np.float64), colors


def test_an_object_with_points_is_accepted_with_its_normals_and_unit_colours():
    points, normals = sphere(4000)
    cam = front_camera()
    cloud = FakeOpen3DCloud(points, normals, np.tile([[1.0, 0.0, 0.0]], (len(points), 1)))
    np.testing.assert_array_equal(pointvis.visible(cloud, cam), pointvis.visible(points, cam, normals=normals))
    image = pointvis.render(cloud, cam, shading=False)
    assert tuple(image[32, 32]) == (255, 0, 0)  # 1.0 is full red, not 1 of 255
    empty = FakeOpen3DCloud(points, np.zeros((0, 3)), np.zeros((0, 3)))  # Open3D's "none"
    assert pointvis.visible(empty, cam).shape == (len(points),)


def test_render_accepts_the_dict_read_returns():
    cloud = pointvis.read(os.path.join(DATA_DIR, "spot.ply"))
    cam = pointvis.Camera.framing(cloud, width=96, height=96)
    assert pointvis.render(cloud, cam).shape == (96, 96, 3)


def test_render_color_by_values_and_mask_draw_the_map_and_a_legend():
    points, normals = sphere()
    cam = front_camera(size=128)
    height = points[:, 1].astype(np.float64)
    image = pointvis.render(points, cam, normals=normals, color_by=height, legend="y", shading=False)
    # Top of the sphere (image row small, world y large: +y is up, image v down) is yellow-ish,
    # the bottom purple-ish: green channel high at the top, low at the bottom.
    column = image[:110, 64]  # above the legend strip (15 rows at this size)
    inside = np.where(~np.all(column == 255, axis=1))[0]
    top, bottom = column[inside[0] + 2], column[inside[-1] - 2]
    assert top[1] > bottom[1] + 100
    # The legend strip along the bottom shows the map's both ends.
    strip = image[-20:].reshape(-1, 3)
    assert any((strip == [0x44, 0x01, 0x54]).all(axis=1)) and any((strip == [0xfd, 0xe7, 0x25]).all(axis=1))
    seen = pointvis.visible(points, cam, normals=normals)
    masked = pointvis.render(points, cam, normals=normals, color_by=seen, shading=False)
    assert tuple(masked[64, 64]) == (240, 130, 30)
    with pytest.raises(ValueError, match="color_by"):
        pointvis.render(points, cam, color_by=height[:5])


def test_preview_colours_visible_points_and_greys_hidden_ones():
    points, normals = sphere()
    cam = front_camera(size=128)
    mask = points[:, 0] < 0  # the half with x < 0 (image left) "visible"
    image = pointvis.preview(points, cam, mask, normals=normals, shading=False)
    assert tuple(image[64, 40]) == (240, 130, 30)
    assert tuple(image[64, 88]) == (150, 150, 150)
    with pytest.raises(ValueError, match="mask"):
        pointvis.preview(points, cam, mask[:3])


def test_write_image_png_and_jpeg_and_refuses_other_names(tmp_path):
    image = np.zeros((8, 12, 3), dtype=np.uint8)
    image[:, :6] = (255, 0, 0)
    pointvis.write_image(str(tmp_path / "a.png"), image)
    pointvis.write_image(str(tmp_path / "a.jpg"), image)
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "a.jpg").read_bytes()[:2] == b"\xff\xd8"
    with pytest.raises(ValueError, match="a.bmp"):
        pointvis.write_image(str(tmp_path / "a.bmp"), image)
    with pytest.raises(ValueError, match="uint8"):
        pointvis.write_image(str(tmp_path / "b.png"), image.astype(np.float32))


def test_sample_is_area_uniform_and_repeatable():
    mesh = os.path.join(DATA_DIR, "spot.ply")
    a = pointvis.sample(mesh, n=5000, seed=3)
    b = pointvis.sample(mesh, n=5000, seed=3)
    assert a["positions"].shape == (5000, 3) and a["normals"].shape == (5000, 3)
    np.testing.assert_array_equal(a["positions"], b["positions"])
    assert not np.array_equal(a["positions"], pointvis.sample(mesh, n=5000, seed=4)["positions"])
    np.testing.assert_allclose(np.linalg.norm(a["normals"], axis=1), 1, atol=1e-5)


def test_every_function_has_a_docstring():
    for name in dir(pointvis):
        obj = getattr(pointvis, name)
        if callable(obj) and not name.startswith("_"):
            assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
