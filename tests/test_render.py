"""worlds.render: backend selection and the offscreen camera, with real MuJoCo rendering."""

from __future__ import annotations

import ctypes.util
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from worlds import render

SCENE = """
<mujoco>
  <visual><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <light pos="0 -1 2" dir="0 0.5 -1" castshadow="false"/>
    <body name="box">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size=".1 .1 .1" rgba="1 0 0 1"/>
    </body>
    <camera name="front" pos="0 -1 0" xyaxes="1 0 0 0 0 1" fovy="60"/>
  </worldbody>
</mujoco>
"""

LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}


def _scene():
    import mujoco

    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return mujoco, model, data


def _run(code: str, backend: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    if backend:
        env["MUJOCO_GL"] = backend
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _need(backend: str) -> None:
    if ctypes.util.find_library(LIBRARIES[backend]) is None:
        pytest.skip(f"lib{LIBRARIES[backend]} is not installed (scripts/setup.sh installs it)")


def test_frame_shows_the_scene_and_follows_the_state():
    mujoco, model, data = _scene()
    with render.OffscreenCamera(model, data, "front", 32, 48) as camera:
        frame = camera.frame()
        assert frame.shape == (32, 48, 3) and frame.dtype == np.uint8
        centre = frame[16, 24].astype(int)
        assert centre[0] > 100 and centre[1] < 80 and centre[2] < 80, (
            f"expected the red box at the centre, got {centre}"
        )
        assert frame[0, 0].max() < 60, "background should be dark"
        assert np.array_equal(camera.frame(), frame), "same state, same picture"
        data.qpos[0] = 0.3  # slide the box to the right
        mujoco.mj_forward(model, data)
        moved = camera.frame()
        assert not np.array_equal(moved, frame)
        red = (moved[..., 0] > 100) & (moved[..., 1] < 80)
        assert np.flatnonzero(red.any(axis=0)).mean() > 30, "the box should appear right of centre"
    assert camera.closed


def test_close_is_idempotent_and_frame_after_close_fails():
    _, model, data = _scene()
    camera = render.OffscreenCamera(model, data, 0, 8, 8)
    camera.close()
    camera.close()
    with pytest.raises(RuntimeError, match="after close"):
        camera.frame()


@pytest.mark.parametrize(
    "camera, height, width, message",
    [
        ("back", 8, 8, "no camera 'back'; its cameras are: front"),
        (3, 8, 8, r"camera must be a camera name or an id in \[0, 1\)"),
        ("front", 0, 8, r"height must be an integer in \[1, 480\]"),
        ("front", 8, 5000, r"width must be an integer in \[1, 640\]"),
    ],
)
def test_bad_camera_options_are_refused(camera, height, width, message):
    _, model, data = _scene()
    with pytest.raises(ValueError, match=message):
        render.OffscreenCamera(model, data, camera, height, width)


def test_unknown_backend_is_refused(monkeypatch):
    monkeypatch.setattr(render, "_backend", None)
    monkeypatch.setenv("MUJOCO_GL", "vulkan")
    with pytest.raises(ValueError, match="MUJOCO_GL='vulkan'.*egl, osmesa"):
        render.ensure_backend()


def test_no_working_backend_names_the_packages(monkeypatch):
    monkeypatch.setattr(render, "_backend", None)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(render, "_probe", lambda backend: f"lib for {backend} missing")
    with pytest.raises(RuntimeError) as error:
        render.ensure_backend()
    for package in ("libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libosmesa6"):
        assert package in str(error.value)


@pytest.mark.slow
def test_unset_backend_is_chosen_and_exported():
    done = _run(
        """
        import os
        from worlds.render import ensure_backend
        print(ensure_backend(), os.environ["MUJOCO_GL"])
        """,
        None,
    )
    assert done.returncode == 0, done.stderr
    chosen, exported = done.stdout.split()
    assert chosen == exported and chosen in render.BACKENDS


FRAME_SCRIPT = f"""
import json, sys
import mujoco
from worlds.render import OffscreenCamera, ensure_backend
model = mujoco.MjModel.from_xml_string({SCENE!r})
data = mujoco.MjData(model)
data.qpos[0] = 0.1
mujoco.mj_forward(model, data)
camera = OffscreenCamera(model, data, "front", 24, 24)
frame = camera.frame()
left_open = OffscreenCamera(model, data, "front", 8, 8)  # closed by the exit hook
print(json.dumps({{"backend": ensure_backend(), "frame": frame.tolist()}}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("backend", render.BACKENDS)
def test_each_backend_renders_and_exits_cleanly(backend):
    _need(backend)
    done = _run(FRAME_SCRIPT, backend)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", f"stderr at exit under {backend}: {done.stderr}"
    assert json.loads(done.stdout)["backend"] == backend


@pytest.mark.slow
def test_backends_render_the_same_picture():
    for backend in render.BACKENDS:
        _need(backend)
    frames = {}
    for backend in render.BACKENDS:
        done = _run(FRAME_SCRIPT, backend)
        assert done.returncode == 0, done.stderr
        frames[backend] = np.array(json.loads(done.stdout)["frame"], dtype=int)
    difference = np.abs(frames["egl"] - frames["osmesa"])
    assert difference.max() <= 2, f"EGL and OSMesa frames differ by up to {difference.max()}"
    assert frames["egl"].max() > 100, "the frame should show the lit box"
