"""Bad arguments raise vrt.VrtError subclasses with a message that says what was wrong."""

import numpy as np
import pytest

import vrt

VOL = np.zeros((4, 5, 6), np.float32)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda s: s.add_volume(np.zeros((4, 5), np.float32)), vrt.ArgumentError, ["3-D", "2-D", "(4, 5)"]),
        (lambda s: s.add_volume(np.zeros((2, 3, 4, 5), np.float32)), vrt.ArgumentError, ["3-D", "4-D"]),
        (lambda s: s.add_volume(np.zeros((0, 3, 4), np.float32)), vrt.ArgumentError, ["zero size", "(0, 3, 4)"]),
        (lambda s: s.add_volume(VOL, spacing=(1.0, float("nan"), 1.0)), vrt.ArgumentError, ["spacing", "NaN"]),
        (lambda s: s.add_volume(VOL, spacing=(1.0, 0.0, 1.0)), vrt.ArgumentError, ["spacing", "> 0"]),
        (lambda s: s.add_volume(VOL, origin=(0.0, float("inf"), 0.0)), vrt.ArgumentError, ["origin", "not a finite number"]),
        (lambda s: s.add_volume(VOL, spacing=(1.0, 1.0)), vrt.ArgumentError, ["spacing", "three numbers"]),
        (lambda s: s.add_volume(VOL.astype(np.int32)), vrt.ArgumentError, ["unsupported dtype", "int32", "astype"]),
        (lambda s: s.add_volume(np.full((3, 3, 3), np.nan, np.float32)), vrt.ArgumentError, ["no finite voxel"]),
        (lambda s: s.add_volume(VOL, axes="yxz"), vrt.ArgumentError, ["axes", "zyx"]),
        (lambda s: s.add_volume(VOL, transfer="no-such-colormap-or-preset"), vrt.ArgumentError, ["no-such-colormap-or-preset"]),
        (lambda s: s.add_volume(VOL, transfer={"points": [], "bogus": 1}), vrt.ArgumentError, ["transfer", "bogus"]),
        (lambda s: s.set(no_such_setting=1), vrt.ArgumentError, ["unknown setting", "no_such_setting", "step_size"]),
        (lambda s: s.set(ao={"strenght": 0.5}), vrt.ArgumentError, ["unknown ao setting key", "strenght", "strength"]),
        (lambda s: s.set(step_size="fine"), vrt.ArgumentError, ["step_size", "invalid type"]),
        (lambda s: s.set(step_size=-1.0), vrt.ArgumentError, ["step size", "[0.01, 8]"]),
        (lambda s: s.set(width=0), vrt.ArgumentError, ["resolution", "0x"]),
        (lambda s: s.look_at((0, 0, 0), (0, 0, 0)), vrt.ArgumentError, ["eye and target coincide"]),
        (lambda s: s.add_light(type="spot"), vrt.ArgumentError, ["light", "spot"]),
        (lambda s: s.add_mesh(np.zeros((3, 2)), [[0, 1, 2]]), vrt.ArgumentError, ["vertices", "(N, 3)"]),
        (lambda s: s.add_mesh(np.eye(3), [[0, 1, 3]]), vrt.ArgumentError, ["face 0", "past the 3 vertices"]),
        (lambda s: s.add_mesh(np.eye(3), [[0, -1, 2]]), vrt.ArgumentError, ["face indices"]),
        (lambda s: s.load("/nonexistent/map.mrc"), vrt.LoadError, ["/nonexistent/map.mrc"]),
        (lambda s: s.load("notes.txt"), vrt.LoadError, ["unknown file format", ".mrc"]),
        (lambda s: s.set_transfer(3, "grey"), vrt.ArgumentError, ["no volume instance 3"]),
        (lambda s: s.load("x.mrc", material={"opacity": 0.5}), vrt.ArgumentError, ["material", "meshes"]),
        (lambda s: s.load("x.obj", transfer="grey"), vrt.ArgumentError, ["transfer", "volumes"]),
    ],
)
def test_bad_arguments_raise_with_a_message(call, exc, words):
    s = vrt.Scene()
    with pytest.raises(exc) as e:
        call(s)
    assert isinstance(e.value, vrt.VrtError)
    msg = str(e.value)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_unknown_keyword_of_the_constructor_raises():
    with pytest.raises(vrt.ArgumentError, match="unknown setting `colour`"):
        vrt.Scene(colour=1)


def test_render_errors(renderer):
    s = vrt.Scene(width=8, height=8)
    with pytest.raises(vrt.ArgumentError, match="dtype"):
        renderer.render(s, dtype="float16")
    with pytest.raises(vrt.ArgumentError, match="resolution"):
        renderer.render(s, 0, 8)
    with pytest.raises(vrt.GpuError, match="no adapter matches"):
        vrt.Renderer(adapter="no-such-gpu-anywhere")


def test_scene_errors_name_the_scene_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[settings]\nstep_sise = 0.5\n")
    with pytest.raises(vrt.SceneError) as e:
        vrt.load_scene(p)
    assert "bad.toml" in str(e.value) and "step_sise" in str(e.value)
    with pytest.raises(vrt.SceneError, match="cannot read"):
        vrt.load_scene(tmp_path / "missing.toml")
