"""Jupyter display, images, camera and settings helpers, matplotlib colormaps."""

import numpy as np
import pytest

import vrt

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def small_scene():
    s = vrt.Scene(width=40, height=30, shadows=False)
    z, y, x = np.mgrid[-1:1:16j, -1:1:16j, -1:1:16j]
    s.add_volume(np.exp(-3 * (x * x + y * y + z * z)), transfer=[(0.0, (1, 1, 1, 0)), (1.0, (1, 0.8, 0.5, 0.6))])
    return s


def test_repr_png_of_scene_and_image(renderer, monkeypatch):
    monkeypatch.setattr(vrt, "_default", renderer)
    s = small_scene()
    png = s._repr_png_()
    assert png.startswith(PNG_MAGIC)
    img = s.render()
    assert isinstance(img, vrt.Image) and img.shape == (30, 40, 4) and img.dtype == np.uint8
    assert img._repr_png_() == png
    f = s.render(dtype="float32")
    assert f.dtype == np.float32
    # vrt's own 8-bit conversion of the float buffer gives the uint8 image.
    assert np.array_equal(vrt._to_rgba8(f), np.asarray(img))
    assert f._repr_png_() == png
    assert img[0]._repr_png_() is None  # a row is no image


def test_renderer_render_returns_an_image(renderer):
    img = renderer.render(small_scene(), 20, 10)
    assert isinstance(img, vrt.Image) and img.shape == (10, 20, 4)
    assert img._repr_png_().startswith(PNG_MAGIC)


def test_save_png(renderer, tmp_path):
    s = small_scene()
    s.save_png(tmp_path / "a.png", renderer=renderer)
    assert (tmp_path / "a.png").read_bytes().startswith(PNG_MAGIC)


def test_camera_orbit_and_fit():
    s = small_scene()
    cam = s.camera
    assert set(cam) == {"eye", "target", "up", "projection"}
    s.orbit(90.0)
    c2 = s.camera
    d0 = np.subtract(cam["eye"], cam["target"])
    d1 = np.subtract(c2["eye"], c2["target"])
    assert np.isclose(np.linalg.norm(d0), np.linalg.norm(d1), rtol=1e-5)
    assert abs(np.dot(d0, d1)) < 1e-4 * np.dot(d0, d0)  # a quarter turn about up
    s.camera = {"projection": {"type": "orthographic", "height": 3.0}}
    assert s.camera["projection"] == {"type": "orthographic", "height": 3.0}
    s.fit()
    assert s.camera["projection"]["type"] == "orthographic"


def test_settings_keywords_use_the_scene_file_names():
    s = vrt.Scene(step_size=0.25, ao=True, background=(0.1, 0.2, 0.3))
    st = s.settings
    assert st["step_size"] == 0.25 and st["ao"]["enabled"] is True
    assert np.allclose(st["background"], [0.1, 0.2, 0.3, 1.0])
    s.set(ao={"strength": 0.5, "directions": 8})
    assert s.settings["ao"]["strength"] == 0.5 and s.settings["ao"]["enabled"] is True
    s.lights = [{"type": "directional", "direction": [0, -1, 0]}]
    assert s.lights[0]["type"] == "directional" and s.lights[0]["intensity"] == 1.0


def test_adapters_lists_the_renderer_adapter(renderer):
    names = vrt.adapters()
    assert names and any(renderer.adapter.split(" (")[0] in n for n in names)


def test_matplotlib_colormap_transfer(renderer):
    pytest.importorskip("matplotlib")
    s = small_scene()
    s.set_transfer(0, "viridis")
    pts = s.volume_info(0)["transfer"]["points"]
    assert len(pts) == 32 and pts[0]["rgba"][3] == 0.0
    import matplotlib

    assert np.allclose(pts[-1]["rgba"][:3], matplotlib.colormaps["viridis"](1.0)[:3], atol=1e-6)
    img = s.render(renderer=renderer)
    assert img[..., :3].std() > 0
    tf = vrt.colormap_transfer("magma", -1.0, 2.0, opacity=0.25, n=4)
    assert [p["value"] for p in tf["points"]] == [-1.0, 0.0, 1.0, 2.0]
    with pytest.raises(vrt.ArgumentError, match="range"):
        vrt.colormap_transfer("magma", 1.0, 1.0)
