"""Movies rendered as Ray tasks: ``vrt.render_movie(scene, path, frames, cluster="ray")`` and
``python -m vrt.ray_movie`` (what ``vrt movie --ray ADDRESS`` runs).

The driver bundles the scene (a scene file whose data files travel with it, the movie and figure
tables inside) and puts it into Ray's object store once; each frame is one task (``num_gpus=1``
where the cluster has GPUs, else one CPU) that loads the bundle once per worker process, renders
its frame to PNG bytes and returns them. Failed tasks are retried (``max_retries``; a worker that
dies, or an exception). The driver writes the frames in order as ``frame_000000.png`` ... (each
through a ``.part`` file, so ``resume`` keeps whole frames only) and encodes them with ffmpeg as
``vrt movie`` does. A frame rendered alone equals the same frame of a one-process movie bit for
bit. Needs ``pip install ray`` (and the ``vrt`` wheel on every node).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
from typing import Any, Optional, Sequence, Union

from . import _vrt

_INSTALL = "rendering a movie on Ray needs the `ray` package on the driver and every worker: pip install ray"


def _ray():
    try:
        import ray
    except ImportError as e:
        raise _vrt.ArgumentError(_INSTALL) from e
    return ray


def frame_path(folder: str, i: int) -> str:
    """The file of frame ``i`` in a frame folder (as ``vrt movie`` names it)."""
    return os.path.join(folder, f"frame_{i:06d}.png")


# One loaded scene (and renderer) per worker process, keyed by the bundle's digest.
_WORKER: dict = {}


def _worker_scene(bundle: dict):
    import vrt

    key = bundle["digest"]
    if key not in _WORKER:
        _WORKER.clear()
        d = tempfile.mkdtemp(prefix="vrt-ray-")
        for name, data in bundle["files"].items():
            with open(os.path.join(d, name), "wb") as f:
                f.write(data)
        path = os.path.join(d, "scene.toml")
        with open(path, "w") as f:
            f.write(bundle["text"])
        _WORKER[key] = (vrt.load_scene(path), vrt.default_renderer(), d)
    return _WORKER[key]


def _render_frame(bundle: dict, i: int, fail_once: Optional[str]) -> bytes:
    """One frame as PNG bytes (a Ray task's body). ``fail_once``: a folder for a test hook whose
    first attempt at each frame kills its worker process (Ray then retries the task)."""
    if fail_once is not None:
        mark = os.path.join(fail_once, f"failed_{i}")
        if not os.path.exists(mark):
            open(mark, "w").close()
            os._exit(1)
    scene, renderer, d = _worker_scene(bundle)
    return _vrt._movie_frame(renderer, scene, i, os.path.join(d, f"frame_{i}.png.part"))


def _bundle(scene, spec: dict, figure: dict, width, height) -> tuple:
    work = tempfile.mkdtemp(prefix="vrt-ray-bundle-")
    try:
        text, files, frames = _vrt._movie_bundle(scene, work, spec, figure, width, height)
        data = {}
        for name, path in files:
            with open(path, "rb") as f:
                data[name] = f.read()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    h = hashlib.sha256(text.encode())
    for name in sorted(data):
        h.update(name.encode())
        h.update(data[name])
    return {"text": text, "files": data, "digest": h.hexdigest()}, frames


def render_on_ray(
    scene,
    out: Union[str, os.PathLike],
    spec: dict,
    figure: Optional[dict] = None,
    *,
    address: Optional[str] = None,
    resume: bool = False,
    keep_frames: bool = False,
    width: Optional[int] = None,
    height: Optional[int] = None,
    num_gpus: Optional[float] = None,
    max_retries: int = 3,
    progress=None,
    _fail_once: Optional[str] = None,
) -> tuple:
    """Renders the movie ``spec`` (``[movie]`` keys) of ``scene`` with ``figure`` (``[figure]``
    keys) as Ray tasks into ``out`` (a folder of PNG frames, or .mp4 / .webm through ffmpeg).
    Connects to ``address`` (``"auto"``, ``"ray://host:10001"``, ...) unless Ray is already
    initialised (then the running one; without an address, a local one). ``num_gpus`` per task:
    default 1 where the cluster has GPUs, else 0 (one CPU each). Returns (frames rendered,
    frames kept by ``resume``)."""
    ray = _ray()
    out = os.fspath(out)
    ext = os.path.splitext(out)[1].lower()
    encode = ext not in ("", "/") and not os.path.isdir(out)
    if encode and ext not in (".mp4", ".mov", ".mkv", ".webm"):
        raise _vrt.ArgumentError(f"{out}: unknown movie container {ext}; use .mp4 (H.264), .webm (VP9) or a folder for PNG frames")
    folder = out + ".frames" if encode else out
    bundle, frames = _bundle(scene, spec, figure or {}, width, height)
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False) if address else ray.init(log_to_driver=False)
    if num_gpus is None:
        num_gpus = 1 if ray.cluster_resources().get("GPU", 0) >= 1 else 0
    os.makedirs(folder, exist_ok=True)
    if os.path.exists(frame_path(folder, 0)) and not resume:
        for i in range(frames):
            p = frame_path(folder, i)
            if os.path.exists(p):
                os.remove(p)
    todo = [i for i in range(frames) if not (resume and os.path.isfile(frame_path(folder, i)))]
    task = ray.remote(_render_frame).options(num_gpus=num_gpus, num_cpus=0 if num_gpus else 1, max_retries=max_retries, retry_exceptions=True)
    ref = ray.put(bundle)
    refs = [task.remote(ref, i, _fail_once) for i in todo]
    for n, (i, r) in enumerate(zip(todo, refs)):
        data = ray.get(r)
        p = frame_path(folder, i)
        with open(p + ".part", "wb") as f:
            f.write(data)
        os.replace(p + ".part", p)
        if progress is not None:
            progress(n + 1, len(todo))
    if encode:
        _vrt._encode_movie(folder, out, float(spec.get("fps", 30.0)), spec.get("codec"))
        if not keep_frames:
            shutil.rmtree(folder, ignore_errors=True)
    return len(todo), frames - len(todo)


def movie_spec(frames: Optional[int] = None, camera: str = "turntable", keyframes: Optional[Sequence[dict]] = None, **movie: Any) -> dict:
    """A ``[movie]`` dict from ``Scene.movie``'s arguments."""
    spec = dict(movie, path=camera)
    if frames is not None:
        spec["frames"] = frames
    if keyframes is not None:
        spec["keyframes"] = list(keyframes)
    return spec


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m vrt.ray_movie --scene S.toml -o OUT [--address A] [--spec JSON] [--figure JSON]``:
    the movie of scene file S as Ray tasks (the driver of ``vrt movie --ray``)."""
    ap = argparse.ArgumentParser(prog="python -m vrt.ray_movie", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", required=True, help="scene file (.toml)")
    ap.add_argument("-o", "--output", required=True, help="a folder for PNG frames, or movie.mp4 / movie.webm")
    ap.add_argument("--address", default=None, help="Ray address (auto, ray://head:10001, ...)")
    ap.add_argument("--spec", default=None, help="the [movie] table as JSON (default: the scene file's)")
    ap.add_argument("--figure", default=None, help="the [figure] table as JSON (default: the scene file's)")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--keep-frames", action="store_true")
    ap.add_argument("--max-retries", type=int, default=3)
    a = ap.parse_args(argv)
    try:
        _ray()
        import vrt

        scene = vrt.load_scene(a.scene)
        spec = json.loads(a.spec) if a.spec else scene.movie_table
        figure = json.loads(a.figure) if a.figure else scene.figure_table
        done = {"n": 0}

        def progress(n, total):
            done["n"] = n
            print(f"\rframe {n}/{total}", end="", file=sys.stderr, flush=True)

        rendered, kept = render_on_ray(
            scene, a.output, spec, figure, address=a.address, resume=a.resume, keep_frames=a.keep_frames, max_retries=a.max_retries, progress=progress
        )
        print(f"\nwrote {a.output} ({rendered} frames rendered on Ray, {kept} kept)", file=sys.stderr)
        return 0
    except _vrt.VrtError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
