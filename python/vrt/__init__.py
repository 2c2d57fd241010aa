"""vrt: real-time ray tracing of volumetric data (cryo-EM maps, CT scans) with triangle meshes.

    import numpy as np, vrt
    scene = vrt.Scene(width=640, height=480)
    scene.add_volume(density, spacing=(1.06, 1.06, 1.06), transfer="density")   # density[z, y, x]
    img = scene.render()          # (480, 640, 4) uint8, shown inline in Jupyter
    img.save_png("map.png")

A `Renderer` opens the GPU once and is reused (``Scene.render`` uses a shared default one);
settings, camera and lights take the scene file's names (``vrt_core::scene_file``), and
``Scene.save(path)`` / ``vrt.load_scene(path)`` round-trip through a TOML scene file. Every
error is a ``vrt.VrtError`` subclass carrying vrt's message.
"""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _vrt
from ._vrt import ArgumentError, GpuError, LoadError, Renderer, SceneError, VrtError, __version__, adapters

__all__ = [
    "Renderer",
    "Scene",
    "Image",
    "adapters",
    "load_scene",
    "render_movie",
    "default_renderer",
    "colormap_transfer",
    "PRESETS",
    "VrtError",
    "ArgumentError",
    "LoadError",
    "SceneError",
    "GpuError",
    "__version__",
]

#: Transfer-function presets keyed to a volume's statistics (as in scene files).
PRESETS = ("grey", "density", "diverging")

_default: Optional[Renderer] = None


def default_renderer() -> Renderer:
    """The renderer ``Scene.render`` uses when none is given (opened on first use, then kept)."""
    global _default
    if _default is None:
        _default = Renderer()
    return _default


class Image(np.ndarray):
    """A rendered (H, W, 4) image: a numpy array that shows itself inline in Jupyter and saves as PNG.

    uint8 images are RGBA as written to PNG; float32 images are vrt's linear premultiplied
    colour buffer (converted to 8 bits as vrt does for PNG: clamp to [0, 1], times 255, rounded).
    """

    def _repr_png_(self) -> Optional[bytes]:
        if self.ndim != 3 or self.shape[2] != 4 or self.size == 0:
            return None
        return _vrt.encode_png(_to_rgba8(self))

    def to_png(self) -> bytes:
        """The image as PNG bytes."""
        if self.ndim != 3 or self.shape[2] != 4:
            raise ArgumentError(f"to_png: expected an (H, W, 4) image, got shape {self.shape}")
        return _vrt.encode_png(_to_rgba8(self))

    def save_png(self, path: Union[str, os.PathLike]) -> None:
        """Writes the image to a PNG file."""
        data = self.to_png()
        with open(path, "wb") as f:
            f.write(data)


def _to_rgba8(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype == np.uint8:
        return np.ascontiguousarray(a)
    # Half away from zero, as vrt's read_rgba8 rounds.
    return np.floor(np.clip(np.asarray(a, dtype=np.float32), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def _colormap(name: str):
    try:
        import matplotlib
    except ImportError as e:
        raise ArgumentError(
            f"transfer {name!r} is neither a vrt preset {PRESETS} nor usable as a matplotlib colormap: "
            "matplotlib is not installed (pip install matplotlib)"
        ) from e
    try:
        return matplotlib.colormaps[name]
    except KeyError:
        raise ArgumentError(f"transfer {name!r} is neither a vrt preset {PRESETS} nor a matplotlib colormap name") from None


def colormap_transfer(
    name: str,
    lo: float,
    hi: float,
    opacity: Union[float, Sequence[float], np.ndarray] = (0.0, 0.8),
    n: int = 32,
) -> dict:
    """A transfer function (a scene-file ``points`` dict) from a matplotlib colormap.

    ``n`` control points sample colormap ``name`` uniformly over the data values ``[lo, hi]``.
    ``opacity`` is the opacity per voxel: a number (constant), a pair (a linear ramp from the
    first to the second value) or ``n`` values. Needs matplotlib (an optional dependency).
    """
    cmap = _colormap(name)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ArgumentError(f"colormap_transfer: the value range [{lo}, {hi}] must be finite with hi > lo")
    if n < 2:
        raise ArgumentError(f"colormap_transfer: n = {n} must be >= 2")
    t = np.linspace(0.0, 1.0, n)
    op = np.asarray(opacity, dtype=np.float64)
    if op.ndim == 0:
        alpha = np.full(n, float(op))
    elif op.shape == (2,):
        alpha = op[0] + (op[1] - op[0]) * t
    elif op.shape == (n,):
        alpha = op
    else:
        raise ArgumentError(f"colormap_transfer: opacity must be a number, a pair or {n} values, got shape {op.shape}")
    if not np.all((alpha >= 0) & (alpha <= 1)):
        raise ArgumentError("colormap_transfer: opacities must be in [0, 1]")
    rgba = np.asarray(cmap(t), dtype=np.float64)
    pts = [{"value": float(lo + (hi - lo) * ti), "rgba": [float(c[0]), float(c[1]), float(c[2]), float(a)]} for ti, c, a in zip(t, rgba, alpha)]
    return {"points": pts}


def _colormap_request(transfer: Any):
    """The matplotlib colormap a transfer argument names, or None for everything vrt reads itself."""
    if isinstance(transfer, str) and transfer not in PRESETS:
        return _colormap(transfer)
    return None


class Scene(_vrt.Scene):
    __doc__ = _vrt.Scene.__doc__

    def add_volume(
        self,
        array: Any,
        spacing: Optional[Sequence[float]] = None,
        origin: Optional[Sequence[float]] = None,
        transfer: Any = None,
        *,
        axes: str = "zyx",
        name: Optional[str] = None,
        transform: Any = None,
    ) -> int:
        if not isinstance(array, np.ndarray):
            array = np.asarray(array)
        if not array.dtype.isnative:
            array = array.astype(array.dtype.newbyteorder("="))
        cmap = _colormap_request(transfer)
        i = super().add_volume(array, spacing, origin, None if cmap is not None else transfer, axes=axes, name=name, transform=transform)
        if cmap is not None:
            self._set_colormap(i, transfer)
        return i

    add_volume.__doc__ = (_vrt.Scene.add_volume.__doc__ or "") + (
        "\n\n``transfer``: a preset name (" + ", ".join(PRESETS) + "), a matplotlib colormap name "
        "(see ``colormap_transfer``; spans the volume's value range), a list of ``(value, (r, g, b, a))`` "
        "points, or a scene-file dict. Default: the grey preset."
    )

    def add_mesh(self, vertices: Any, faces: Any, *, material: Optional[dict] = None, transform: Any = None, name: Optional[str] = None) -> int:
        v = np.ascontiguousarray(vertices, dtype=np.float32)
        f = np.asarray(faces)
        if f.size and not np.issubdtype(f.dtype, np.integer):
            raise ArgumentError(f"add_mesh: faces must hold integer vertex indices, got dtype {f.dtype}")
        if f.size and (f.min() < 0 or f.max() > np.iinfo(np.uint32).max):
            raise ArgumentError(f"add_mesh: face indices must be in [0, {np.iinfo(np.uint32).max}], got [{f.min()}, {f.max()}]")
        f = np.ascontiguousarray(f, dtype=np.uint32)
        return super().add_mesh(v, f, material=material, transform=transform, name=name)

    add_mesh.__doc__ = _vrt.Scene.add_mesh.__doc__

    def load(self, path: Union[str, os.PathLike], transfer: Any = None, **kwargs: Any) -> int:
        cmap = _colormap_request(transfer)
        i = super().load(os.fspath(path), None if cmap is not None else transfer, **kwargs)
        if cmap is not None:
            self._set_colormap(i, transfer)
        return i

    load.__doc__ = _vrt.Scene.load.__doc__

    def set_transfer(self, instance: int, transfer: Any) -> None:
        if _colormap_request(transfer) is not None:
            self._set_colormap(instance, transfer)
        else:
            super().set_transfer(instance, transfer)

    set_transfer.__doc__ = _vrt.Scene.set_transfer.__doc__

    def _set_colormap(self, instance: int, name: str) -> None:
        st = self.volume_info(instance)["stats"]
        lo, hi = st["min"], st["max"]
        if not hi > lo:
            hi = lo + 1.0
        super().set_transfer(instance, colormap_transfer(name, lo, hi))

    def render(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        renderer: Optional[Renderer] = None,
        dtype: str = "uint8",
        refine: bool = True,
        max_frames: Optional[int] = None,
    ) -> Image:
        """Renders the scene (default size: the ``width``/``height`` settings) with ``renderer``
        (default: ``vrt.default_renderer()``); returns an (H, W, 4) ``Image``, uint8 RGBA or,
        with ``dtype="float32"``, the linear premultiplied colour buffer. Streamed volumes
        refine until nothing the view wants is missing (at most ``max_frames``), or with
        ``refine=False`` show one frame of what is resident (see ``Renderer.render``)."""
        r = renderer if renderer is not None else default_renderer()
        return r.render(self, width, height, dtype=dtype, refine=refine, max_frames=max_frames).view(Image)

    def save_png(self, path: Union[str, os.PathLike], width: Optional[int] = None, height: Optional[int] = None, *, renderer: Optional[Renderer] = None) -> None:
        """Renders the scene and writes it to a PNG file."""
        self.render(width, height, renderer=renderer).save_png(path)

    def save_image(
        self,
        path: Union[str, os.PathLike],
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        supersample: int = 1,
        transparent: bool = False,
        renderer: Optional[Renderer] = None,
        **figure: Any,
    ) -> int:
        """Renders a figure into the PNG at ``path``: ``supersample`` x ``supersample`` samples
        per pixel, a ``transparent`` background (straight alpha), and any other key of the scene
        file's ``[figure]`` table (``outline_width``, ``outline_color``, ``depth_cue``,
        ``depth_cue_start``, ``depth_cue_end``, ``png16``, ``tile``, ...). Any size: past the
        adapter's limits it renders in tiles, seamlessly. Returns the number of tiles."""
        r = renderer if renderer is not None else default_renderer()
        fig = dict(figure, supersample=supersample, transparent=transparent)
        return _vrt._save_image(r, self, os.fspath(path), width, height, fig)

    def movie(
        self,
        out: Union[str, os.PathLike],
        frames: Optional[int] = None,
        *,
        camera: str = "turntable",
        keyframes: Optional[Sequence[dict]] = None,
        resume: bool = False,
        keep_frames: bool = False,
        width: Optional[int] = None,
        height: Optional[int] = None,
        figure: Optional[dict] = None,
        renderer: Optional[Renderer] = None,
        **movie: Any,
    ) -> tuple:
        """Renders a movie: ``camera`` is ``"turntable"``, ``"rock"``, ``"keyframes"`` or
        ``"still"``; ``keyframes`` a list of dicts with the scene file's keyframe keys
        (``frame``, ``eye``, ``target``, ``up``, ``fov``, ``iso_level``, ``opacity``, ``clip``,
        ``ease``); other keywords are ``[movie]`` keys (``axis``, ``degrees``, ``rock_degrees``,
        ``cycles``, ``fps``, ``codec``, ``volume``, ``isosurface``, ``clip_plane``). ``out`` is a
        folder (PNG frames ``frame_000000.png``, ...) or a ``.mp4`` / ``.webm`` file (needs
        ``ffmpeg`` on PATH). ``figure`` holds ``[figure]`` keys for every frame. Returns
        (frames rendered, frames kept by ``resume``)."""
        r = renderer if renderer is not None else default_renderer()
        spec = dict(movie, path=camera)
        if frames is not None:
            spec["frames"] = frames
        if keyframes is not None:
            spec["keyframes"] = list(keyframes)
        return _vrt._movie(r, self, os.fspath(out), spec, figure or {}, resume, keep_frames, width, height)

    def _repr_png_(self) -> bytes:
        """Jupyter's inline view: a render at the scene's ``width``/``height`` settings."""
        return self.render().to_png()


def load_scene(path: Union[str, os.PathLike]) -> Scene:
    """Reads a TOML scene file (volumes, meshes, lights, camera, settings; paths relative to it)."""
    s = Scene()
    s._take_from(_vrt.load_scene(os.fspath(path)))
    return s


def render_movie(
    scene: Scene,
    path: Union[str, os.PathLike],
    frames: Optional[int] = None,
    *,
    cluster: Optional[str] = None,
    address: Optional[str] = None,
    camera: str = "turntable",
    keyframes: Optional[Sequence[dict]] = None,
    figure: Optional[dict] = None,
    width: Optional[int] = None,
    height: Optional[int] = None,
    resume: bool = False,
    keep_frames: bool = False,
    renderer: Optional[Renderer] = None,
    num_gpus: Optional[float] = None,
    max_retries: int = 3,
    **movie: Any,
) -> tuple:
    """Renders a movie of ``scene`` into ``path`` (a folder of PNG frames or .mp4 / .webm), with
    ``Scene.movie``'s arguments. ``cluster=None``: in this process (``Scene.movie``);
    ``cluster="ray"``: each frame a Ray task (``vrt.ray_movie``; ``address`` of the cluster, or
    the running / a local Ray; ``num_gpus`` per task, default 1 where Ray has GPUs; failed tasks
    retried ``max_retries`` times). Both write the same frames bit for bit. Returns (frames
    rendered, frames kept by ``resume``)."""
    from . import ray_movie

    spec = ray_movie.movie_spec(frames, camera, keyframes, **movie)
    if cluster is None:
        r = renderer if renderer is not None else default_renderer()
        return _vrt._movie(r, scene, os.fspath(path), spec, figure or {}, resume, keep_frames, width, height)
    if cluster != "ray":
        raise ArgumentError(f"render_movie: cluster {cluster!r}: expected None (this process) or \"ray\"")
    return ray_movie.render_on_ray(
        scene, path, spec, figure, address=address, resume=resume, keep_frames=keep_frames, width=width, height=height, num_gpus=num_gpus, max_retries=max_retries
    )
