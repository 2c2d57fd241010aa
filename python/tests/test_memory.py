"""Rendering 100 frames in a loop from Python does not grow memory.

Measured three ways around 100 renders from Python, each compared where needed with the same
100 frames rendered in a loop inside Rust (`Renderer.time_frames(..., gpu_timestamps=False)`:
render, wait, read back; same scene, same renderer):

* tracemalloc: Python allocations do not grow (< 64 KiB).
* the heap's live bytes (glibc `mallinfo2`: in-use chunks + mmapped blocks, which holds the
  numpy images too, since their memory comes from Rust): the Python loop adds at most 1 MiB
  more than the Rust loop. Keeping the 100 images alive adds 7.3 MiB (checked by hand).
* the resident set: the Python loop adds at most 3 MiB more than the Rust loop.

Why relative: on lavapipe (Mesa 22.3) the driver itself holds about 1.6 MiB more per frame of
this scene, in the Rust loop and in the `vrt` binary alike (`vrt render --frames 60` at 64x48
reaches 450 MB max RSS against 208 MB for 10 frames; heaptrack attributes it to many small
allocations from JIT-compiled shader code, freed at teardown). Freed driver memory also absorbs
small leaks in the RSS, which is why the live-bytes measure carries the tight bound. On a driver
that does not grow, the bounds are absolute.
"""

import ctypes
import ctypes.util
import gc
import os
import tracemalloc

import numpy as np

import vrt

W, H = 160, 120
FRAMES = 100
MIB = 2.0**20


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]


def _live_heap():
    """Live heap bytes (glibc >= 2.33), or None where mallinfo2 is missing."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        f = libc.mallinfo2
    except (OSError, AttributeError):
        return None
    f.restype = _MallInfo2

    def live():
        m = f()
        return m.uordblks + m.hblkhd

    return live


def test_100_frames_do_not_grow_memory(renderer):
    live = _live_heap()
    s = vrt.Scene(width=W, height=H, shadows=False)
    z, y, x = np.mgrid[-1:1:24j, -1:1:24j, -1:1:24j]
    s.add_volume(np.exp(-4 * (x * x + y * y + z * z)).astype(np.float32), transfer="density")
    for _ in range(5):  # warm up: upload, target, pipeline, allocator pools
        s.render(renderer=renderer)
    renderer.time_frames(s, frames=5, warmup=0, gpu_timestamps=False)
    gc.collect()

    tracemalloc.start()
    py0, _ = tracemalloc.get_traced_memory()
    rss0, heap0 = rss_bytes(), live() if live else 0
    for _ in range(FRAMES):
        img = s.render(renderer=renderer)
        assert img.shape == (H, W, 4)
        del img
    gc.collect()
    py1, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss1, heap1 = rss_bytes(), live() if live else 0
    renderer.time_frames(s, frames=FRAMES, warmup=0, gpu_timestamps=False)
    rss2, heap2 = rss_bytes(), live() if live else 0

    print(
        f"growth over {FRAMES} frames: RSS Python loop {(rss1 - rss0) / MIB:.2f} MiB, Rust loop {(rss2 - rss1) / MIB:.2f} MiB; "
        f"live heap Python loop {(heap1 - heap0) / MIB:.3f} MiB, Rust loop {(heap2 - heap1) / MIB:.3f} MiB"
    )
    assert py1 - py0 < 64 * 1024, f"Python allocations grew by {py1 - py0} bytes over {FRAMES} frames"
    if live:
        assert (heap1 - heap0) <= (heap2 - heap1) + 1 * MIB, (
            f"the Python loop grew the live heap by {(heap1 - heap0) / MIB:.3f} MiB, the same frames rendered in Rust by {(heap2 - heap1) / MIB:.3f} MiB"
        )
    assert (rss1 - rss0) <= (rss2 - rss1) + 3 * MIB, (
        f"the Python loop grew the RSS by {(rss1 - rss0) / MIB:.2f} MiB, the same frames rendered in Rust by {(rss2 - rss1) / MIB:.2f} MiB"
    )
