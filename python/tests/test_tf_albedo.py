"""The path tracer's albedo per transfer-function point through the Python API: the
``(value, rgba, albedo)`` tuple and the ``{"value", "rgba", "albedo"}`` dict give a point its
albedo (read back from ``volume_info``), points without one carry none, and a bad albedo is an
ArgumentError naming the key and the point. No rendering: the GPU side is tested in
``tests/path_trace_albedo.rs``."""

import numpy as np
import pytest

import vrt

VOL = np.ones((4, 4, 4), dtype=np.float32)


def points(s, instance=0):
    return s.volume_info(instance)["transfer"]["points"]


def test_tuple_and_dict_points_carry_their_albedo():
    s = vrt.Scene(width=16, height=16)
    s.add_volume(VOL, transfer=[(0.0, (1, 1, 1, 0.2), 0.3), (2.0, (1, 0.5, 0, 0.8))])
    s.add_volume(VOL, transfer={"points": [{"value": 0.0, "rgba": [1, 1, 1, 0.2]}, {"value": 2.0, "rgba": [1, 1, 1, 0.8], "albedo": 1.0}]})
    p0, p1 = points(s, 0), points(s, 1)
    assert p0[0]["albedo"] == pytest.approx(0.3) and "albedo" not in p0[1]
    assert "albedo" not in p1[0] and p1[1]["albedo"] == 1.0
    # Two-element points read as before: no albedo anywhere.
    s.set_transfer(0, [(0.0, (0, 0, 0, 0)), (1.0, (1, 1, 1, 1))])
    assert all("albedo" not in p for p in points(s, 0))


@pytest.mark.parametrize("bad", [1.5, -0.25])
def test_bad_point_albedo_names_the_key_and_point(bad):
    s = vrt.Scene(width=16, height=16)
    with pytest.raises(vrt.ArgumentError) as e:
        s.add_volume(VOL, transfer=[(0.0, (1, 1, 1, 0.2), 0.5), (2.0, (1, 1, 1, 0.8), bad)])
    msg = str(e.value)
    assert "albedo" in msg and "point 1" in msg, msg


def test_nan_point_albedo_is_refused():
    # NaN never reaches the point: the conversion refuses any non-finite number.
    s = vrt.Scene(width=16, height=16)
    with pytest.raises(vrt.ArgumentError) as e:
        s.add_volume(VOL, transfer=[(0.0, (1, 1, 1, 0.2), float("nan")), (2.0, (1, 1, 1, 0.8))])
    assert "transfer" in str(e.value) and "finite" in str(e.value), str(e.value)
