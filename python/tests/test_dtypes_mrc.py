"""Every dtype and both memory orders give the same picture as the same data loaded from an MRC
file written by mrcfile (vrt's MRC reader places the centre of voxel 0 at the header ORIGIN and
steps by the voxel size, which is what `add_volume(origin=, spacing=)` means)."""

import numpy as np
import pytest

mrcfile = pytest.importorskip("mrcfile")

import vrt  # noqa: E402

SHAPE = (14, 17, 20)  # (z, y, x): three different lengths, so a swapped axis shows
SPACING = (0.5, 0.75, 1.25)  # x, y, z
ORIGIN = (-4.0, 2.5, 1.0)  # x, y, z


def field():
    """A smooth asymmetric blob in [0, 1] on the (z, y, x) grid."""
    z, y, x = np.meshgrid(*(np.linspace(-1, 1, n) for n in SHAPE), indexing="ij")
    r2 = (x - 0.3) ** 2 + (1.4 * (y + 0.2)) ** 2 + (0.8 * z) ** 2
    return np.exp(-3.0 * r2) + 0.25 * (x > 0.5) * (z < 0)


def as_dtype(f, dtype):
    info = np.iinfo(dtype) if np.issubdtype(dtype, np.integer) else None
    if info is None:
        return (f * 3.0 - 1.0).astype(dtype)
    lo, hi = max(info.min, -1000), min(info.max, 30000)
    return np.round(lo + f * (hi - lo)).astype(dtype)


def scene_for(values_range):
    lo, hi = values_range
    s = vrt.Scene(width=64, height=48, shadows=False)
    return s, [(lo, (0.2, 0.4, 1.0, 0.0)), (lo + 0.5 * (hi - lo), (1.0, 0.8, 0.3, 0.3)), (hi, (1.0, 1.0, 1.0, 0.9))]


def render(renderer, array_or_path, rng, **kw):
    s, tf = scene_for(rng)
    if isinstance(array_or_path, np.ndarray):
        s.add_volume(array_or_path, spacing=SPACING, origin=ORIGIN, transfer=tf, **kw)
    else:
        s.load(array_or_path, transfer=tf)
    s.look_at((12.0, 14.0, 30.0), (1.0, 9.0, 9.0), fov_y_deg=40.0)
    return s.render(renderer=renderer, dtype="float32"), s


def write_mrc(path, data):
    with mrcfile.new(str(path), overwrite=True) as m:
        m.set_data(data)
        m.voxel_size = SPACING  # x, y, z
        m.header.origin = ORIGIN  # x, y, z: the centre of voxel 0 in vrt's reader


@pytest.mark.parametrize("dtype", [np.uint8, np.int8, np.uint16, np.int16, np.float32, np.float64])
def test_dtype_and_order_match_the_mrc_file(renderer, tmp_path, dtype):
    a = as_dtype(field(), dtype)
    rng = (float(a.min()), float(a.max()))
    img_c, s = render(renderer, np.ascontiguousarray(a), rng)
    img_f, _ = render(renderer, np.asfortranarray(a), rng)
    info = s.volume_info(0)
    assert info["dims"] == [SHAPE[2], SHAPE[1], SHAPE[0]]
    assert "C-ordered" in info["format"]
    assert np.count_nonzero(img_c[..., 3] > 0.05) > 200, "the blob should cover the image"
    # Both memory orders hold the same voxels: the same picture, bit for bit.
    assert np.array_equal(img_c, img_f)
    # mrcfile has no float64 mode, and writes uint8 as mode 6 (uint16).
    on_disk = a.astype(np.float32) if dtype == np.float64 else a
    path = tmp_path / "blob.mrc"
    write_mrc(path, on_disk)
    img_m, sm = render(renderer, path, rng)
    mi = sm.volume_info(0)
    assert mi["dims"] == info["dims"]
    assert np.allclose(mi["origin"], ORIGIN) and np.allclose(mi["spacing"], SPACING)
    if dtype == np.uint8:
        # The MRC file holds uint16 (mode 6): it gives exactly the picture of the same values
        # as a uint16 array. vrt uploads uint8 volumes as 8-bit unorm texels and every other
        # type as 16-bit floats normalised to the value range; the two texel formats are
        # filtered at different precision (lavapipe interpolates 8-bit texels in 8-bit fixed
        # point), which bounds the uint8 picture's difference.
        img_16, _ = render(renderer, a.astype(np.uint16), rng)
        assert np.array_equal(img_m, img_16)
        worst = np.abs(img_m - img_c).max()
        mean = np.abs(img_m - img_c).mean()
        assert worst < 0.02 and mean < 1e-3, f"uint8 array vs its uint16 MRC file: worst difference {worst}, mean {mean}"
    else:
        worst = np.abs(img_m - img_c).max()
        assert worst <= 1e-6, f"{np.dtype(dtype).name} array vs MRC: worst difference {worst}"


def test_xyz_axes_and_strided_views(renderer):
    a = as_dtype(field(), np.float32)
    rng = (float(a.min()), float(a.max()))
    ref, _ = render(renderer, a, rng)
    # array[x, y, z] given as such; a Fortran-ordered transpose is x fastest in memory.
    xyz = np.asfortranarray(a.transpose(2, 1, 0))
    img, s = render(renderer, xyz, rng, axes="xyz")
    assert "Fortran-ordered" in s.volume_info(0)["format"] and "memcpy" in s.volume_info(0)["format"]
    assert np.array_equal(img, ref)
    # A strided view (every voxel of a twice-as-large array) is read in one strided pass.
    big = np.zeros((SHAPE[0], SHAPE[1], 2 * SHAPE[2]), np.float32)
    big[:, :, ::2] = a
    img2, s2 = render(renderer, big[:, :, ::2], rng)
    assert "strided" in s2.volume_info(0)["format"]
    assert np.array_equal(img2, ref)


def test_byte_swapped_arrays_are_read_by_value(renderer):
    a = as_dtype(field(), np.int16)
    rng = (float(a.min()), float(a.max()))
    ref, _ = render(renderer, a, rng)
    img, _ = render(renderer, a.astype(a.dtype.newbyteorder(">")), rng)
    assert np.array_equal(img, ref)
