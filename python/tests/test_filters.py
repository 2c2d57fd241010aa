"""Scene.filtered: a filtered copy of a volume as a new volume (vrt_core::filters)."""

import numpy as np
import pytest

import vrt


def test_invert_and_bin_of_an_array():
    s = vrt.Scene()
    a = np.arange(4 * 6 * 8, dtype=np.float32).reshape(4, 6, 8)  # z, y, x
    i = s.add_volume(a)
    j = s.filtered(i, ["bin:2", "invert"])
    assert j == i + 1 and s.volume_count == 2
    info = s.volume_info(j)
    assert info["dims"] == [4, 3, 2]
    assert info["voxel_type"] == "f32"
    # Bin 2 of a ramp is its block means; invert maps the min to the max.
    binned = a.reshape(2, 2, 3, 2, 4, 2).mean(axis=(1, 3, 5))
    assert info["stats"]["min"] == pytest.approx(binned.min())
    assert info["stats"]["max"] == pytest.approx(binned.max())
    assert s.volume_info(i)["dims"] == [8, 6, 4], "the source is unchanged"


def test_bad_filters_are_argument_errors():
    s = vrt.Scene()
    i = s.add_volume(np.ones((3, 3, 3), np.float32))
    for bad, words in [("gaussian:0", ["sigma", "> 0"]), ("bin:0", ["at least 1"]), ("blur", ["blur", "unknown filter"])]:
        with pytest.raises(vrt.ArgumentError) as e:
            s.filtered(i, bad)
        for w in words:
            assert w in str(e.value)
