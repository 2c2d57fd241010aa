"""OME-Zarr from a URL: a 2-level, 2-channel pyramid written here by hand (Zarr v2, raw
little-endian u16 chunks) and served by Python's http.server on 127.0.0.1. Scene.load(url,
level=1, channel=1) renders bit for bit like the same level-1 voxels added from numpy (so the
loaded values and placement equal the field), the scene's TOML names the URL with its level and
channel, and a URL with no metadata is an error naming it."""

import functools
import http.server
import json
import threading

import numpy as np
import pytest

import vrt

# Level 0 is (z, y, x) = (10, 12, 14); level 1 takes every second voxel.
SHAPE0 = (10, 12, 14)


def field(c):
    z, y, x = np.mgrid[0 : SHAPE0[0], 0 : SHAPE0[1], 0 : SHAPE0[2]]
    return (x + 10 * y + 100 * z + 1000 * c).astype("<u2")


def write_pyramid(root):
    root.mkdir()
    (root / ".zgroup").write_text(json.dumps({"zarr_format": 2}))
    axes = [{"name": "c", "type": "channel"}] + [{"name": n, "type": "space"} for n in "zyx"]
    datasets = [{"path": str(l), "coordinateTransformations": [{"type": "scale", "scale": [1] + [2**l] * 3}]} for l in range(2)]
    (root / ".zattrs").write_text(json.dumps({"multiscales": [{"version": "0.4", "axes": axes, "datasets": datasets}]}))
    for l in range(2):
        data = np.stack([field(c)[:: 2**l, :: 2**l, :: 2**l] for c in range(2)])
        d = root / str(l)
        d.mkdir()
        meta = {"zarr_format": 2, "shape": list(data.shape), "chunks": [1, 4, 4, 4], "dtype": "<u2", "compressor": None, "fill_value": 0, "order": "C", "filters": None}
        (d / ".zarray").write_text(json.dumps(meta))
        for c in range(data.shape[0]):
            for k in range(0, data.shape[1], 4):
                for j in range(0, data.shape[2], 4):
                    for i in range(0, data.shape[3], 4):
                        chunk = np.zeros((1, 4, 4, 4), "<u2")
                        part = data[c : c + 1, k : k + 4, j : j + 4, i : i + 4]
                        chunk[:, : part.shape[1], : part.shape[2], : part.shape[3]] = part
                        (d / f"{c}.{k // 4}.{j // 4}.{i // 4}").write_bytes(chunk.tobytes())
    return data


@pytest.fixture
def server(tmp_path):
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path))
    handler.log_message = lambda *a: None
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    t = threading.Thread(target=httpd.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}", tmp_path
    httpd.shutdown()


def test_load_a_url_with_level_and_channel(renderer, server):
    base, root = server
    level1 = write_pyramid(root / "field.zarr")[1]
    url = f"{base}/field.zarr"
    s = vrt.Scene(width=40, height=32)
    assert s.load(url, level=1, channel=1) == 0
    ref = vrt.Scene(width=40, height=32)
    ref.add_volume(np.ascontiguousarray(level1), spacing=(2, 2, 2))
    for sc in (s, ref):
        sc.look_at((40, 30, 60), (13, 11, 9), fov_y_deg=40.0)
    img = s.render(renderer=renderer, dtype="float32")
    want = ref.render(renderer=renderer, dtype="float32")
    assert img[..., :3].std() > 0, "the render shows nothing"
    assert np.array_equal(img, want), f"worst difference {np.abs(img - want).max()}"
    text = s.to_toml()
    assert f'file = "{url}"' in text and "level = 1" in text and "channel = 1" in text, text


def test_a_url_without_metadata_is_an_error_naming_it(server):
    base, _ = server
    url = f"{base}/nothing.zarr"
    with pytest.raises(Exception, match=f"{url}/.zattrs"):
        vrt.Scene().load(url)
    with pytest.raises(Exception, match="OME-Zarr"):
        vrt.Scene().load("x.mrc", level=1)
