"""Figures and movies from Python (issue 27): Scene.save_image (supersampling, transparent
background, outlines) and Scene.movie (a turntable into PNG frames, resume)."""

import os
import struct
import zlib

import numpy as np
import pytest

import vrt


def read_png(path):
    """An 8- or 16-bit RGBA PNG as an (H, W, 4) array (the standard's five row filters)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack(">IIBB", body[:10])
            assert color == 6, "RGBA"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    bpp = 4 * depth // 8
    stride = w * bpp
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)], np.uint8).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        for i in range(stride):
            a = cur[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[i] = (line[i] + p) & 0xFF
        out[y] = cur
        prev = cur
    img = out.astype(np.uint8).reshape(h, w, bpp)
    if depth == 16:
        img = (img[:, :, 0::2].astype(np.uint16) << 8) | img[:, :, 1::2]
    return img


def small_scene():
    s = vrt.Scene(width=32, height=24)
    z, y, x = np.mgrid[0:16, 0:16, 0:16]
    ball = 1.0 - np.sqrt((x - 4.5) ** 2 + (y - 7.5) ** 2 + (z - 7.5) ** 2) / 6.0  # off-centre: a turn shows
    s.add_volume(ball.astype(np.float32), transfer="density")
    s.set(background=[0.2, 0.3, 0.4, 1.0])
    return s


def test_save_image_is_the_render_and_transparent_supersampled_outlined_figures_differ(renderer, tmp_path):
    s = small_scene()
    plain = tmp_path / "plain.png"
    assert s.save_image(plain, renderer=renderer) == 1
    assert np.array_equal(read_png(plain), np.asarray(s.render(renderer=renderer)))
    fig = tmp_path / "fig.png"
    s.save_image(fig, 40, 30, supersample=2, transparent=True, outline_width=1, renderer=renderer)
    img = read_png(fig)
    assert img.shape == (30, 40, 4)
    assert img[0, 0, 3] == 0, "a transparent corner"
    assert img[:, :, 3].max() > 0, "the volume shows"
    with pytest.raises(vrt.ArgumentError, match="supersample 0"):
        s.save_image(fig, supersample=0, renderer=renderer)
    with pytest.raises(vrt.ArgumentError, match="unknown field"):
        s.save_image(fig, outline_widht=2, renderer=renderer)


def test_a_turntable_movie_has_its_frames_and_resumes(renderer, tmp_path):
    s = small_scene()
    camera = s.camera
    out = tmp_path / "frames"
    assert s.movie(out, 4, renderer=renderer) == (4, 0)
    names = sorted(os.listdir(out))
    assert names == [f"frame_{i:06d}.png" for i in range(4)]
    assert s.camera == camera, "the scene's camera is restored"
    # Frame 0 is the scene's own camera: the same PNG as save_image writes.
    still = tmp_path / "still.png"
    s.save_image(still, renderer=renderer)
    assert open(out / names[0], "rb").read() == open(still, "rb").read()
    assert open(out / names[1], "rb").read() != open(still, "rb").read()
    os.remove(out / names[2])
    assert s.movie(out, 4, resume=True, renderer=renderer) == (1, 3)
    with pytest.raises(vrt.ArgumentError, match="at least one frame"):
        s.movie(out, 0, renderer=renderer)
    with pytest.raises(vrt.ArgumentError, match="out of order"):
        s.movie(out, camera="still", keyframes=[{"frame": 3, "opacity": 1.0}, {"frame": 1, "opacity": 0.5}], renderer=renderer)
