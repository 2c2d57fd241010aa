"""Molecules from Python: PDB and mmCIF files as spheres and cylinders, alone and inside their map."""

import numpy as np
import pytest

import vrt
from conftest import DATA


def differing_share(img, bg):
    """Share of the pixels that differ from the background colour (8-bit, by more than 2)."""
    diff = np.abs(img[..., :3].astype(np.int16) - np.array(bg, dtype=np.int16)).max(axis=-1)
    return float((diff > 2).mean())


@pytest.mark.parametrize("name", ["3pqr.pdb", "1U19.cif"])
def test_load_a_molecule_file(renderer, name):
    s = vrt.Scene(width=48, height=36, background=(0.0, 0.0, 0.0))
    i = s.load(DATA / name)
    assert i == 0 and s.molecule_count == 1 and s.volume_count == 0
    img = s.render(renderer=renderer)
    share = differing_share(img, (0, 0, 0))
    assert 0.02 < share < 0.9, f"{name}: {share:.1%} of the pixels show the molecule"


def test_representations_and_a_map_in_one_picture(renderer):
    s = vrt.Scene(width=48, height=36, background=(0.0, 0.0, 0.0), transparency=True)
    s.load(DATA / "3pqr.ccp4.gz", transfer="density")
    s.add_molecule(
        DATA / "3pqr.pdb",
        representations=[
            {"style": "space-filling", "color": "chain", "selection": "protein", "opacity": 0.3},
            {"style": "licorice", "color": [1.0, 0.2, 0.2], "selection": "ligand"},
        ],
    )
    assert (s.volume_count, s.molecule_count) == (1, 1)
    with_model = s.render(renderer=renderer, dtype="float32")
    s2 = vrt.Scene(width=48, height=36, background=(0.0, 0.0, 0.0), transparency=True)
    s2.load(DATA / "3pqr.ccp4.gz", transfer="density")
    s2.camera = s.camera
    map_only = s2.render(renderer=renderer, dtype="float32")
    assert np.abs(with_model - map_only).max() > 0.05, "the model changes the picture"
    text = s.to_toml()
    assert "[[molecules]]" in text and "space-filling" in text


def test_bad_molecule_arguments_raise():
    s = vrt.Scene()
    with pytest.raises(vrt.ArgumentError, match="unknown style"):
        s.add_molecule(DATA / "3pqr.pdb", style="spaghetti")
    with pytest.raises(vrt.ArgumentError, match="selection"):
        s.add_molecule(DATA / "3pqr.pdb", selection="chain")
    with pytest.raises(vrt.ArgumentError, match="not both"):
        s.add_molecule(DATA / "3pqr.pdb", style="licorice", representations=[{"style": "licorice"}])
    with pytest.raises(vrt.ArgumentError, match="assembly"):
        s.add_molecule(DATA / "3pqr.pdb", assembly="99")
    with pytest.raises(vrt.LoadError, match="missing.cif"):
        s.add_molecule(DATA / "missing.cif")
    assert s.molecule_count == 0
