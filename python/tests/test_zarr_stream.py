"""Streaming an OME-Zarr from its own levels in Python (Scene.load(..., storage="streamed"),
Renderer(gpu_memory=..., host_cache=...)): the test writes a 4-level pyramid by hand (Zarr v2, raw
little-endian u16 in 8^3 chunks; level 0 a 64^3 Gaussian blob peaking at 65535, each coarser
level the rounded 2x2x2 mean of the one below), opens it locally and from 127.0.0.1 (Python's
http.server), and renders it through a GPU brick cache of 1/8 of level 0. The refined render
equals the bricked render of level 0 loaded into memory within the pool-rounding tolerance of
tests/stream_zarr.rs (0.01/255: llvmpipe's filter weights depend on a brick's slot in the pool);
the first frame (refine=False) is the coarse one and differs; the stats show the bricks read and
the pool within its budget. Bad storage arguments are errors naming the argument."""

import functools
import http.server
import json
import threading

import numpy as np
import pytest

import vrt

N = 64
CHUNK = 8
LEVELS = 4
LEVEL0_BYTES = N**3 * 2
GPU_MEMORY = LEVEL0_BYTES // 8
HOST_CACHE = "256KiB"
# tests/stream_zarr.rs's bound on the refined frame against the resident render, in 1/255.
TOLERANCE = 0.01
# A view of the blob at about one level-0 voxel per pixel.
EYE, TARGET = (32.0, 40.0, 92.0), (32.0, 32.0, 32.0)
TRANSFER = [(3000, (1.0, 1.0, 1.0, 0.0)), (60000, (1.0, 0.9, 0.8, 0.8))]


def level0():
    z, y, x = np.mgrid[0:N, 0:N, 0:N].astype(np.float64)
    r2 = (x - 32) ** 2 + (y - 32) ** 2 + (z - 32) ** 2
    # Peaks at 65535 and falls to 0: the range of u16, so level 0 in memory is normalised as
    # the streamed volume (whose texels span the data type's range).
    return np.round(65535 * np.exp(-r2 / 18)).astype("<u2")


def halve(d):
    """The rounded (half up) 2x2x2 mean."""
    s = sum(d[k :: 2, j :: 2, i :: 2].astype(np.uint32) for k in (0, 1) for j in (0, 1) for i in (0, 1))
    return ((s + 4) // 8).astype("<u2")


def write_pyramid(root):
    root.mkdir()
    (root / ".zgroup").write_text(json.dumps({"zarr_format": 2}))
    axes = [{"name": n, "type": "space"} for n in "zyx"]
    datasets = [
        {
            "path": str(l),
            "coordinateTransformations": [
                {"type": "scale", "scale": [2.0**l] * 3},
                {"type": "translation", "translation": [(2.0**l - 1) / 2] * 3},
            ],
        }
        for l in range(LEVELS)
    ]
    (root / ".zattrs").write_text(json.dumps({"multiscales": [{"version": "0.4", "axes": axes, "datasets": datasets}]}))
    levels = [level0()]
    for _ in range(1, LEVELS):
        levels.append(halve(levels[-1]))
    for l, data in enumerate(levels):
        d = root / str(l)
        d.mkdir()
        meta = {"zarr_format": 2, "shape": list(data.shape), "chunks": [CHUNK] * 3, "dtype": "<u2", "compressor": None, "fill_value": 0, "order": "C", "filters": None}
        (d / ".zarray").write_text(json.dumps(meta))
        n = data.shape[0] // CHUNK
        for k in range(n):
            for j in range(n):
                for i in range(n):
                    chunk = data[k * CHUNK : (k + 1) * CHUNK, j * CHUNK : (j + 1) * CHUNK, i * CHUNK : (i + 1) * CHUNK]
                    (d / f"{k}.{j}.{i}").write_bytes(np.ascontiguousarray(chunk).tobytes())
    return levels


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def pyramid(tmp_path_factory):
    """The pyramid on disk and served over HTTP: (path, url)."""
    root = tmp_path_factory.mktemp("zarr_stream")
    write_pyramid(root / "blob.zarr")
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(root)))
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield root / "blob.zarr", f"http://127.0.0.1:{httpd.server_address[1]}/blob.zarr"
    httpd.shutdown()


def scene(source, **load):
    s = vrt.Scene(width=64, height=64, adaptive_step=0.0)
    s.load(source, TRANSFER, **load)
    s.look_at(EYE, TARGET, fov_y_deg=30.0)
    return s


def diff255(a, b):
    return float(np.abs(a.astype(np.float64) - b.astype(np.float64)).max() * 255)


@pytest.fixture(scope="module")
def resident(pyramid):
    """The bricked render of level 0 loaded into memory (the same brick size)."""
    r = vrt.Renderer(bricks="always", brick_size=8)
    img = r.render(scene(pyramid[0], level=0), dtype="float32")
    assert r.last_stream_stats is None, "nothing streams in memory"
    assert img[..., 3].max() > 0.5, "the reference shows the blob"
    return img


@pytest.fixture(scope="module")
def streaming():
    """One renderer (one device: its pipelines are built once) with a GPU brick cache of 1/8 of
    level 0; each scene object gets its own upload and streamers."""
    r = vrt.Renderer(brick_size=8, gpu_memory=GPU_MEMORY, host_cache=HOST_CACHE)
    assert r.storage == {"bricks": "auto", "brick_size": 8, "gpu_memory": GPU_MEMORY, "host_cache": 256 << 10}
    return r


@pytest.mark.parametrize("over", ["file", "http"])
def test_streamed_render_converges_to_the_resident_one(streaming, pyramid, resident, over):
    source = pyramid[0] if over == "file" else pyramid[1]
    s = scene(source, storage="streamed")
    info = s.volume_info(0)
    assert tuple(info["dims"]) == (N >> (LEVELS - 1),) * 3, f"only the coarsest level is in memory: {info['dims']}"
    r = streaming

    first = r.render(s, dtype="float32", refine=False)
    st = r.last_stream_stats
    assert st["frames"] == 1 and st["requested"] > 0, st
    d_first = diff255(first, resident)
    assert d_first > 5, f"the first frame is coarse: it differs from level 0 by only {d_first:.3f}/255"

    img = r.render(s, dtype="float32")
    st = r.last_stream_stats
    d = diff255(img, resident)
    print(f"{over}: first frame {d_first:.3f}/255, refined {d:.5f}/255 after {st['frames']} more frames; {st}")
    assert st["converged"] and st["end"] == "converged" and st["missing"] == 0, st
    assert st["frames"] <= 16, st
    assert st["failed"] == 0 and not st["warnings"], st["warnings"]
    assert st["uploaded"] > 0 and st["resident"] > 1, st
    assert 0 < st["pool_bytes"] <= GPU_MEMORY < LEVEL0_BYTES, st
    assert st["host_peak"] <= st["host_cache"] == 256 << 10, st
    assert d <= TOLERANCE, f"the refined frame differs from the resident render by {d:.5f}/255 (allowed {TOLERANCE}/255)"

    # A second render of the same view: everything is resident already, one frame.
    again = r.render(s, dtype="float32")
    assert r.last_stream_stats["frames"] == 1 and r.last_stream_stats["requested"] == 0, r.last_stream_stats
    assert diff255(again, resident) <= TOLERANCE


def test_bad_storage_arguments_name_themselves(pyramid):
    for kw, match in [
        ({"bricks": "sometimes"}, "bricks"),
        ({"gpu_memory": "lots"}, "gpu_memory"),
        ({"gpu_memory": 0}, "gpu_memory"),
        ({"gpu_memory": -5}, "gpu_memory"),
        ({"gpu_memory": 1.5}, "gpu_memory"),
        ({"host_cache": "3 parsecs"}, "host_cache.*unknown unit"),
        ({"brick_size": 12}, "brick_size"),
    ]:
        with pytest.raises(vrt.ArgumentError, match=match):
            vrt.Renderer(**kw)
    # A cache that cannot hold the coarsest level and one brick more: refused when the scene is
    # prepared, naming the argument (not the CLI's flag).
    s = vrt.Scene(width=16, height=16)
    s.load(pyramid[0], storage="streamed")
    with pytest.raises(vrt.GpuError, match=r"coarsest level needs 1 .*\(Renderer\(gpu_memory=\.\.\.\)\)"):
        vrt.Renderer(brick_size=8, gpu_memory=1000).render(s)
    with pytest.raises(vrt.ArgumentError, match="storage=\"disk\""):
        vrt.Scene().load(pyramid[0], storage="disk")
    with pytest.raises(vrt.ArgumentError, match="OME-Zarr"):
        vrt.Scene().load("x.mrc", storage="streamed")


def test_render_arguments_of_streaming(renderer, pyramid):
    s = scene(pyramid[0], storage="streamed")
    with pytest.raises(vrt.ArgumentError, match="max_frames"):
        renderer.render(s, max_frames=0)
    with pytest.raises(vrt.ArgumentError, match="max_frames"):
        renderer.render(s, refine=False, max_frames=3)


def test_a_scene_file_keeps_the_streamed_storage(streaming, pyramid, resident, tmp_path):
    s = scene(pyramid[0], storage="streamed")
    s.save(tmp_path / "scene.toml")
    text = (tmp_path / "scene.toml").read_text()
    assert 'storage = "streamed"' in text, text
    back = vrt.load_scene(tmp_path / "scene.toml")
    assert tuple(back.volume_info(0)["dims"]) == (N >> (LEVELS - 1),) * 3, "the scene file opens the coarsest level only"
    r = streaming
    first = back.render(renderer=r, dtype="float32", refine=False)
    st = r.last_stream_stats
    assert st is not None and st["frames"] == 1 and st["requested"] > 0, st
    assert diff255(first, resident) > 5, "one coarse frame"
