"""The FFI boundary: a Rust panic becomes a vrt.VrtError, and rendering releases the GIL."""

import threading
import time

import numpy as np
import pytest

import vrt


def test_a_rust_panic_becomes_a_vrt_error():
    with pytest.raises(vrt.VrtError, match="internal error.*deliberate test panic"):
        vrt._vrt._panic_for_test()
    # The module still works afterwards.
    assert vrt.Scene().volume_count == 0


def test_rendering_releases_the_gil(renderer):
    s = vrt.Scene(width=192, height=144)
    z, y, x = np.mgrid[-1:1:32j, -1:1:32j, -1:1:32j]
    s.add_volume(np.exp(-3 * (x * x + y * y + z * z)).astype(np.float32), transfer="density")
    s.add_mesh([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], [[0, 1, 2]], material={"opacity": 0.5})
    s.render(renderer=renderer)  # upload and compile outside the measurement
    done = threading.Event()
    elapsed = []

    def work():
        t = time.perf_counter()
        for _ in range(3):
            s.render(renderer=renderer)
        elapsed.append(time.perf_counter() - t)
        done.set()

    t = threading.Thread(target=work)
    count = 0
    t.start()
    while not done.is_set():
        count += 1  # runs only while the render thread does not hold the GIL
    t.join()
    # Holding the GIL through a render would let this loop run only between renders (a few
    # switch intervals); released, it runs all the time (millions of iterations per second).
    assert count > 20_000, f"the main thread counted {count} while 3 renders took {elapsed[0]:.3f} s"
