"""A protein loaded from Python opens in the molecule first picture (a cartoon by chain with the
ligands as ball-and-stick), its cartoon built at render time; styles set from Python re-derive
the cartoon or the Gaussian surface at the next render."""

import numpy as np
import pytest

import vrt
from conftest import DATA


def share(img, bg=(0, 0, 0)):
    """Share of the pixels that differ from the background colour (8-bit, by more than 2)."""
    diff = np.abs(img[..., :3].astype(np.int16) - np.array(bg, dtype=np.int16)).max(axis=-1)
    return float((diff > 2).mean())


def test_load_gives_the_first_picture_and_its_cartoon(renderer, monkeypatch):
    # Surface densities on the renderer's GPU even on a CPU adapter (where the default is the
    # CPU, faster there): read at the scene's first render.
    monkeypatch.setenv("VRT_SURFACE_ON", "gpu")
    s = vrt.Scene(width=64, height=48, background=(0.0, 0.0, 0.0))
    i = s.load(DATA / "3pqr.pdb")
    assert s.molecule_styles(i) == ["cartoon", "ball-and-stick"]
    ao = s.settings["ao"]
    assert (ao["enabled"] if isinstance(ao, dict) else ao) is True, "the first picture turns AO on"
    img = s.render(renderer=renderer)
    d = s.derived_geometry
    assert d["cartoon_meshes"] >= 1 and d["cartoon_triangles"] > 10_000, d
    assert d["surfaces"] == 0
    cartoon = share(img)
    assert 0.03 < cartoon < 0.8, f"the cartoon covers {cartoon:.1%}"
    # The derived meshes are not the scene's own.
    assert s.mesh_count == 0
    assert "cartoon" in s.to_toml()

    # Surface by a uniform colour: one Gaussian surface volume, covering more than the cartoon.
    s.set_representations(i, [{"style": "surface", "color": [0.6, 0.7, 0.9], "surface_spacing": 1.0}])
    surf = s.render(renderer=renderer)
    d = s.derived_geometry
    assert d["cartoon_meshes"] == 0 and d["surfaces"] == 1 and d["surface_voxels"] > 1000, d
    # Its density was computed on the renderer's GPU.
    assert d["surface_on"] == "GPU" and d["surface_fallback"] is None, d
    assert s.volume_count == 0
    assert share(surf) > cartoon
    assert np.abs(surf.astype(np.int16) - img.astype(np.int16)).mean() > 2.0

    # Back to space-filling: nothing derived.
    s.set_representations(i, [{"style": "space-filling", "color": "chain"}])
    s.render(renderer=renderer)
    assert s.derived_geometry["cartoon_meshes"] == 0 and s.derived_geometry["surfaces"] == 0


def test_bad_representations_raise():
    s = vrt.Scene()
    i = s.load(DATA / "3pqr.pdb")
    with pytest.raises(vrt.ArgumentError, match="unknown style"):
        s.set_representations(i, [{"style": "spaghetti"}])
    with pytest.raises(vrt.ArgumentError, match="within"):
        s.set_representations(i, [{"style": "cartoon", "selection": "within x of ligand"}])
    with pytest.raises(vrt.ArgumentError, match="no molecule instance"):
        s.set_representations(5, [{"style": "cartoon"}])
    assert s.molecule_styles(i) == ["cartoon", "ball-and-stick"]
