"""Rendering 100 frames in a loop from Python does not grow memory.

Python allocations are measured by tracemalloc (the images are freed: no growth). The process's
resident set is measured around 100 Python renders and around the same 100 frames rendered in a
loop inside Rust (`Renderer.time_frames(..., gpu_timestamps=False)`: render, wait, read back), on the same scene and
renderer. The Python loop may grow the RSS by no more than the Rust loop does, plus 3 MiB:
keeping the 100 images (77 KiB each) alive or leaking their read-back buffers would add 7.5 MiB
or more. On lavapipe (Mesa 22.3) the driver itself grows by about 1.7 MiB per frame of this
scene in the Rust loop too (allocations from JIT-compiled shader code, freed at teardown, seen
with heaptrack on the `vrt` binary), which is why the bound is relative; on a GPU driver that
does not grow, it is the absolute bound.
"""

import gc
import os
import tracemalloc

import numpy as np

import vrt

W, H = 160, 120
FRAMES = 100


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_100_frames_do_not_grow_memory(renderer):
    s = vrt.Scene(width=W, height=H, shadows=False)
    z, y, x = np.mgrid[-1:1:24j, -1:1:24j, -1:1:24j]
    s.add_volume(np.exp(-4 * (x * x + y * y + z * z)).astype(np.float32), transfer="density")
    for _ in range(5):  # warm up: upload, target, pipeline, allocator pools
        s.render(renderer=renderer)
    renderer.time_frames(s, frames=5, warmup=0, gpu_timestamps=False)
    gc.collect()

    tracemalloc.start()
    py0, _ = tracemalloc.get_traced_memory()
    rss0 = rss_bytes()
    for i in range(FRAMES):
        img = s.render(renderer=renderer)
        assert img.shape == (H, W, 4)
        del img
    gc.collect()
    py1, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss1 = rss_bytes()
    renderer.time_frames(s, frames=FRAMES, warmup=0, gpu_timestamps=False)
    rss2 = rss_bytes()

    python_growth, rust_growth = rss1 - rss0, rss2 - rss1
    mib = 2.0**20
    print(f"RSS growth over {FRAMES} frames: Python loop {python_growth / mib:.2f} MiB, Rust loop {rust_growth / mib:.2f} MiB")
    assert py1 - py0 < 64 * 1024, f"Python allocations grew by {py1 - py0} bytes over {FRAMES} frames"
    assert python_growth <= rust_growth + 3 * mib, (
        f"the Python loop grew the RSS by {python_growth / mib:.2f} MiB, the same frames rendered in Rust by {rust_growth / mib:.2f} MiB"
    )
