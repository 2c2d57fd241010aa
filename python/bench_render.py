#!/usr/bin/env python3
"""Python overhead of a render: a 256^3 numpy volume at 1024x768, N frames.

Compares the per-frame wall time of `Renderer.render` called from Python (render, copy-out into
a new numpy array, Python call overhead) with the same work timed inside Rust by
`Renderer.time_frames` (render to GPU idle + uint8 copy-out), and prints one self-describing
line. The issue's bound: Python <= 1.1x (Rust render + copy-out).

    python python/bench_render.py [--adapter NAME] [--frames N] [--size 256] [--width 1024 --height 768] [--dtype uint8]
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np

# Run as a script, Python would put python/ first on the path and import the source tree's
# vrt/ (which has no compiled module): use the installed package.
_here = os.path.dirname(os.path.abspath(__file__))
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != _here]

import vrt  # noqa: E402


def volume(n, dtype):
    """Smooth blobs with some structure (not empty, not solid): a cryo-EM-like density."""
    ax = np.linspace(-1.0, 1.0, n, dtype=np.float32)
    z, y, x = np.meshgrid(ax, ax, ax, indexing="ij", sparse=True)
    f = np.zeros((n, n, n), np.float32)
    rng = np.random.default_rng(7)
    for c, r in zip(rng.uniform(-0.6, 0.6, (12, 3)), rng.uniform(0.08, 0.25, 12)):
        f += np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) / (r * r))
    f /= f.max()
    if dtype == "uint8":
        return np.round(f * 255).astype(np.uint8)
    return f


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--adapter", default=None, help="adapter name substring or backend (see vrt.adapters())")
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--size", type=int, default=256, help="volume edge in voxels")
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=768)
    ap.add_argument("--dtype", choices=["uint8", "float32"], default="uint8", help="voxel type of the volume")
    a = ap.parse_args()

    r = vrt.Renderer(a.adapter)
    vol = volume(a.size, a.dtype)
    t0 = time.perf_counter()
    s = vrt.Scene(width=a.width, height=a.height)
    s.add_volume(vol, spacing=(1.0, 1.0, 1.0), transfer="density")
    s.orbit(30.0, 20.0)
    t_add = time.perf_counter() - t0
    # Upload once (not timed as a frame), then warm up.
    r.render(s)
    prepare_ms = r.last_timing["prepare_ms"]
    for _ in range(a.warmup):
        r.render(s)
    # Interleaved, so that a busy machine slows both sides alike.
    py, rs_render, rs_read, rs_total = [], [], [], []
    for _ in range(a.frames):
        t = time.perf_counter()
        img = r.render(s)
        py.append((time.perf_counter() - t) * 1e3)
        del img
        one = r.time_frames(s, frames=1, warmup=0, gpu_timestamps=False)
        rs_render.append(one["render_ms"])
        rs_read.append(one["readback_ms"])
        rs_total.append(one["total_ms"])
    rust = {"render_ms": statistics.median(rs_render), "readback_ms": statistics.median(rs_read), "total_ms": statistics.median(rs_total)}
    py_ms = statistics.median(py)
    ratio = py_ms / rust["total_ms"]
    # GPU time of the primary pass by timestamps, in separate frames (timing blocks per frame).
    g = r.time_frames(s, frames=a.frames, warmup=0)["gpu_ms"]
    gpu = f"{g:.2f} ms" if g is not None else "n/a"
    print(
        f"vrt python bench: adapter {r.adapter}; volume {a.size}^3 {a.dtype} (add_volume {t_add * 1e3:.0f} ms, upload {prepare_ms:.0f} ms); "
        f"{a.width}x{a.height}, median of {a.frames} frames: python render() {py_ms:.2f} ms; "
        f"rust render {rust['render_ms']:.2f} ms + copy-out {rust['readback_ms']:.2f} ms = {rust['total_ms']:.2f} ms (gpu {gpu}); "
        f"ratio {ratio:.3f} (bound 1.1: {'ok' if ratio <= 1.1 else 'EXCEEDED'})"
    )


if __name__ == "__main__":
    main()
