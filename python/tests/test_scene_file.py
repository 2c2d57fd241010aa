"""Scene files: load every file type vrt reads, and round-trip a scene made from numpy arrays
through save / load_scene."""

import numpy as np
import pytest

import vrt
from conftest import DATA


def blob_scene():
    s = vrt.Scene(width=48, height=40, shadows=True, ao={"enabled": False}, background=(0.1, 0.2, 0.3))
    z, y, x = np.mgrid[-1:1:20j, -1:1:18j, -1:1:16j]
    v = (1000 * np.exp(-3 * ((x - 0.2) ** 2 + y * y + z * z))).astype(np.int16)
    s.add_volume(v, spacing=(0.1, 0.12, 0.09), origin=(-0.75, -1.0, -0.85), transfer="density", transform={"rotate_deg": [0, 30, 0]})
    s.add_mesh([[-1, -1, -0.5], [1, -1, -0.5], [1, 1, -0.5], [-1, 1, -0.5]], [[0, 1, 2], [0, 2, 3]], material={"diffuse": [0.3, 0.7, 0.2], "opacity": 0.6})
    s.add_light(type="point", position=[2, 3, 4], intensity=0.5)
    s.look_at((0.5, 0.7, 4.0), (0, 0, 0), fov_y_deg=38.0)
    return s


def test_save_and_load_scene_round_trip(renderer, tmp_path):
    s = blob_scene()
    before = s.render(renderer=renderer, dtype="float32")
    with pytest.raises(vrt.SceneError, match="scene.save"):
        s.to_toml()  # arrays have no file for the TOML to name
    path = tmp_path / "blob.toml"
    s.save(path)
    assert (tmp_path / "blob.volume0.raw").exists() and (tmp_path / "blob.mesh0.obj").exists()
    back = vrt.load_scene(path)
    assert isinstance(back, vrt.Scene)
    assert (back.volume_count, back.mesh_count, len(back.lights)) == (1, 1, 2)
    assert back.settings == s.settings and back.camera == s.camera
    after = back.render(renderer=renderer, dtype="float32")
    worst = np.abs(after - before).max()
    # The origin moves from the volume into its instance transform (raw files start at 0):
    # the same placement up to float rounding.
    assert worst < 1e-4, f"worst difference after the round trip {worst}"
    # The loaded scene names files only, so it has TOML text of its own, which reads back.
    text = back.to_toml(relative_to=tmp_path)
    assert "blob.volume0.raw" in text and "[settings]" in text
    (tmp_path / "again.toml").write_text(text)
    again = vrt.load_scene(tmp_path / "again.toml")
    assert np.array_equal(again.render(renderer=renderer, dtype="float32"), after)


@pytest.mark.parametrize(
    "name, kw",
    [
        ("EMD-3197.map", {}),
        ("3pqr.ccp4.gz", {}),
        ("esp.dx", {}),
        ("benzene-homo.cube", {}),
        ("BallBinary30x30x30.nrrd", {}),
        ("BallBinary30x30x30.raw", {"raw": {"dims": [30, 30, 30], "type": "i16"}}),
        ("meshes/spot_triangulated.obj", {}),
    ],
)
def test_load_every_file_type(renderer, name, kw):
    path = DATA / name
    if not path.exists():
        pytest.skip(f"{path} not in tests/data")
    s = vrt.Scene(width=32, height=24)
    i = s.load(path, **kw)
    assert i == 0 and s.volume_count + s.mesh_count == 1
    img = s.render(renderer=renderer)
    assert img.shape == (24, 32, 4) and img.dtype == np.uint8
    assert img[..., :3].std() > 0, f"{name}: the render shows nothing"


def test_scene_files_from_the_repository(renderer):
    scenes = sorted((DATA / "scenes").glob("*.toml"))
    assert scenes, "tests/data/scenes has scene files"
    s = vrt.load_scene(scenes[0])
    img = s.render(32, 24, renderer=renderer)
    assert img.shape == (24, 32, 4)
