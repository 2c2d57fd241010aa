"""The constant-box closed form through the Python API: transmittance exp(-sigma L) through a
rotated, non-uniformly scaled box of constant density seen in perspective (the scene of
`tests/render_analytic.rs`), and the same scene built in Rust gives the same float image bit
for bit."""

import numpy as np

import vrt

N, ALPHA, SIZE = 8, 0.2, 48
TRANSLATE, ROTATE_DEG, SCALE = [0.1, -0.05, 0.0], [23.0, 40.0, 11.0], [2.0, 1.6, 1.2]
STEP = 0.37  # an awkward step: the result must not depend on it


def python_scene():
    s = vrt.Scene(width=SIZE, height=SIZE, ambient=1.0, background=[0, 0, 0, 0], shadows=False, early_termination=1.0, step_size=STEP)
    s.clear_lights()
    voxel = np.float32(1.0) / np.float32(N)
    origin = float(np.float32(-0.5) + np.float32(0.5) * voxel)
    s.add_volume(
        np.ones((N, N, N), dtype=np.float32),
        spacing=(float(voxel),) * 3,
        origin=(origin,) * 3,
        transfer=[(0.0, (1.0, 1.0, 1.0, ALPHA)), (2.0, (1.0, 1.0, 1.0, ALPHA))],
        transform={"translate": TRANSLATE, "rotate_deg": ROTATE_DEG, "scale": SCALE},
    )
    s.look_at((0.3, 0.4, 4.0), (0.0, 0.0, 0.0), fov_y_deg=45.0)
    return s


def box_length(m, o, d):
    """Length of the ray (o, d) inside the world box m * [0, 1]^3 (slab method in unit space)."""
    inv = np.linalg.inv(m)
    uo = inv[:3, :3] @ o + inv[:3, 3]
    ud = inv[:3, :3] @ d
    t0, t1 = 0.0, np.inf
    for a in range(3):
        if abs(ud[a]) < 1e-12:
            if not 0.0 <= uo[a] <= 1.0:
                return 0.0
            continue
        a0, a1 = sorted(((0.0 - uo[a]) / ud[a], (1.0 - uo[a]) / ud[a]))
        t0, t1 = max(t0, a0), min(t1, a1)
    return max(t1 - t0, 0.0) * np.linalg.norm(d)


def test_constant_box_matches_exp_minus_sigma_l(renderer):
    s = python_scene()
    img = s.render(renderer=renderer, dtype="float32")
    assert img.shape == (SIZE, SIZE, 4) and img.dtype == np.float32
    info = s.volume_info(0)
    m = np.array(info["unit_to_world"], dtype=np.float64)
    sigma = -np.log(1.0 - ALPHA) / info["reference_length"]
    cam = s.camera
    eye, target, up = (np.array(cam[k], dtype=np.float64) for k in ("eye", "target", "up"))
    w = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(w, up)
    right /= np.linalg.norm(right)
    v = np.cross(right, w)
    h = np.tan(np.radians(45.0) / 2)
    worst, inside = 0.0, 0
    for y in range(SIZE):
        for x in range(SIZE):
            sx = 2 * (x + 0.5) / SIZE - 1
            sy = 1 - 2 * (y + 0.5) / SIZE
            d = w + right * h * sx + v * h * sy
            d /= np.linalg.norm(d)
            length = box_length(m, eye, d)
            expect = np.exp(-sigma * length)
            got = 1.0 - img[y, x, 3]
            worst = max(worst, abs(got - expect))
            inside += length > 0
    assert inside > 400, f"the box should cover many pixels, covered {inside}"
    assert worst < 1e-3, f"worst transmittance error {worst} >= 1e-3"


def test_python_scene_equals_the_rust_scene_bit_for_bit(renderer):
    img = python_scene().render(renderer=renderer, dtype="float32")
    ref = vrt._vrt.rust_constant_box(renderer, N, ALPHA, SIZE, TRANSLATE, ROTATE_DEG, SCALE, STEP)
    assert ref.shape == img.shape
    assert np.count_nonzero(ref[..., 3]) > 400
    diff = np.flatnonzero(img.view(np.uint32) != ref.view(np.uint32))
    assert diff.size == 0, f"{diff.size} float words differ, e.g. {img.ravel()[diff[:4]]} vs {ref.ravel()[diff[:4]]}"
