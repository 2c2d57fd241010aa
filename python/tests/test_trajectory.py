"""Trajectories from Python (issue 26): the models of a multi-model PDB written here are frames;
`Scene.set_frame(n)` then renders exactly the picture of the static model n + 1 (max absolute
difference 1e-5 on the float image, 48x48), and a frame out of range raises LoadError naming
the file."""

import numpy as np
import pytest

import vrt


def write_models(path, models=3, atoms=12):
    lines = []
    for m in range(models):
        lines.append(f"MODEL     {m + 1:4d}")
        for i in range(atoms):
            x, y, z = 1.2 * np.cos(0.7 * i) + 0.4 * m, 1.2 * np.sin(0.7 * i), 0.3 * i - 1.5 - 0.2 * m
            lines.append(f"ATOM  {i + 1:5d}  CA  ALA A{i + 1:4d}    {x:8.3f}{y:8.3f}{z:8.3f}  1.00  0.00           C")
        lines.append("ENDMDL")
    lines.append("END")
    path.write_text("\n".join(lines) + "\n")


def scene_of(path, **kw):
    s = vrt.Scene(width=48, height=48)
    s.add_molecule(path, style="space-filling", color="chain", **kw)
    s.look_at([0, 0, 20], [0, 0, 0], orthographic_height=8)
    return s


def test_set_frame_renders_the_static_model(renderer, tmp_path):
    p = tmp_path / "models.pdb"
    write_models(p)
    s = scene_of(p)
    assert s.frame_count() == 3 and s.frame() == 0
    first = s.render(renderer=renderer, dtype="float32")
    for n in (2, 1, 0):
        s.set_frame(n)
        assert s.frame() == n
        moving = s.render(renderer=renderer, dtype="float32")
        static = scene_of(p, model=n + 1).render(renderer=renderer, dtype="float32")
        assert np.abs(moving - static).max() < 1e-5, n
        if n != 0:
            assert np.abs(moving - first).max() > 0.1, "frames must differ"
    with pytest.raises(vrt.LoadError, match="models.pdb"):
        s.set_frame(3)
