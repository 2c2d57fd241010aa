"""Shared fixtures: one renderer (one GPU device) for the whole test session.

The tests need a GPU adapter; CI installs the lavapipe software Vulkan driver. They read only
files under the repository's `tests/data/`.
"""

import os
import pathlib
import tempfile

import pytest

if not os.environ.get("XDG_RUNTIME_DIR"):
    d = tempfile.mkdtemp(prefix="vrt-xdg-")
    os.chmod(d, 0o700)
    os.environ["XDG_RUNTIME_DIR"] = d

import vrt  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data"


@pytest.fixture(scope="session")
def renderer():
    r = vrt.Renderer()
    print("test adapter:", r.adapter)
    return r
