"""Movies on Ray (issue 27 item 3): a local Ray cluster (``ray.init(num_cpus=2)``, the CPU
adapter) renders a 6-frame movie as Ray tasks, and every frame equals the one-process movie bit
for bit (PNG files compared byte for byte); a worker killed on each task's first attempt (an
injected failure hook) has its task retried; the scene travels in the object store (a worker
loads the bundle, not the driver's files). Skipped, with a printed line, where ray is not
installed."""

import os

import numpy as np
import pytest

import vrt

ray = pytest.importorskip("ray", reason="SKIPPED: ray is not installed (pip install ray)")


def scene(tmp_path):
    # The turntable scene of test_figures (one DVR volume: the same pipeline variant).
    s = vrt.Scene(width=32, height=24)
    z, y, x = np.mgrid[0:16, 0:16, 0:16]
    ball = 1.0 - np.sqrt((x - 4.5) ** 2 + (y - 7.5) ** 2 + (z - 7.5) ** 2) / 6.0
    s.add_volume(ball.astype(np.float32), transfer="density")
    s.set(background=[0.2, 0.3, 0.4, 1.0])
    return s


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_movie_on_ray_equals_the_one_process_movie_and_retries_killed_workers(renderer, tmp_path, local_ray):
    s = scene(tmp_path)
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert vrt.render_movie(s, local, 6, renderer=renderer) == (6, 0)
    fail = tmp_path / "fail"
    fail.mkdir()
    from vrt import ray_movie

    spec = ray_movie.movie_spec(6)
    assert ray_movie.render_on_ray(s, remote, spec, {}, max_retries=2, _fail_once=str(fail)) == (6, 0)
    # Every task's first attempt killed its worker: all 6 were retried.
    assert sorted(os.listdir(fail)) == [f"failed_{i}" for i in range(6)]
    frames = sorted(os.listdir(local))
    assert frames == [f"frame_{i:06d}.png" for i in range(6)] == sorted(os.listdir(remote))
    for f in frames:
        assert (local / f).read_bytes() == (remote / f).read_bytes(), f"{f} differs between Ray and one process"
    assert (local / frames[0]).read_bytes() != (local / frames[3]).read_bytes(), "the turntable turns"
    # The public entry point, resumed: the frames there are kept.
    os.remove(remote / frames[2])
    assert vrt.render_movie(s, remote, 6, cluster="ray", resume=True) == (1, 5)
    assert (local / frames[2]).read_bytes() == (remote / frames[2]).read_bytes()
    with pytest.raises(vrt.ArgumentError, match="cluster"):
        vrt.render_movie(s, remote, 6, cluster="dask")


def test_the_cli_driver_renders_a_scene_file_on_ray(renderer, tmp_path, local_ray):
    """``python -m vrt.ray_movie`` (what ``vrt movie --ray`` runs) on a saved scene file."""
    import json

    from vrt import ray_movie

    s = scene(tmp_path)
    path = tmp_path / "scene.toml"
    s.movie_table = {"frames": 3, "path": "rock"}
    s.figure_table = {"outline_width": 1}
    s.save(path)
    loaded = vrt.load_scene(path)
    assert loaded.movie_table["frames"] == 3 and loaded.movie_table["path"] == "rock" and loaded.figure_table["outline_width"] == 1
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert vrt.render_movie(loaded, local, 3, camera="rock", figure={"outline_width": 1}, renderer=renderer) == (3, 0)
    assert ray_movie.main(["--scene", str(path), "-o", str(remote)]) == 0
    for i in range(3):
        f = f"frame_{i:06d}.png"
        assert (local / f).read_bytes() == (remote / f).read_bytes(), f
    # Bad input: a clear error, exit status 2.
    assert ray_movie.main(["--scene", str(path), "-o", str(remote), "--spec", json.dumps({"frames": 0})]) == 2
