"""Offscreen rendering for every MuJoCo world: backend selection and a camera.

- :func:`ensure_backend` picks the OpenGL backend (``MUJOCO_GL``) once per process:
  the one the user set, else EGL, else OSMesa, each checked by creating a context.
- :class:`OffscreenCamera` renders one MJCF camera of a model to a uint8 RGB array.

Speed: on a machine without a GPU (Mesa llvmpipe) MuJoCo's default visual settings
cost about 30 ms a frame, nearly all of it the shadow map and multisampling. Models
meant to be rendered every step switch both off in their MJCF::

    <visual><quality shadowsize="0" offsamples="0"/></visual>
    <light ... castshadow="false"/>

which brings a small frame (up to about 100x100) to well under 1 ms. The camera
does not change the model's visual settings; it renders what the MJCF asks for.

The backend is fixed per process (PyOpenGL binds its platform on first import), so
set it before anything imports ``OpenGL``; worker processes inherit ``MUJOCO_GL``
from the environment :func:`ensure_backend` sets.

Libraries with an LLVM of their own: Mesa's software EGL and OSMesa load Mesa's
``libLLVM`` with their first context (``import dm_control.suite`` makes one). Loaded
after it, triton's bundled LLVM crashes the process (SIGSEGV, no Python error); torch
imports triton with ``torch._dynamo``, so PPO of stable-baselines3 with pip's torch
crashed in a process that had rendered. ``import worlds`` guards triton's import
(:func:`guard_imports`: where Mesa's LLVM is loaded by then, ``import triton`` raises an
ImportError that names the fix, which torch and stable-baselines3 on a CPU
take as "no triton" and run without), and :func:`ensure_backend` imports triton before a
process's first context when it is installed (:func:`load_before_mesa`), so torch keeps it.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import weakref

import numpy as np

__all__ = ["BACKENDS", "OffscreenCamera", "ensure_backend", "guard_imports", "load_before_mesa"]

# Backends that render without a window, in the order they are tried.
BACKENDS = ("egl", "osmesa")
# MUJOCO_GL values this module accepts when set by the user ("glfw" needs a display).
_ACCEPTED = BACKENDS + ("glfw",)
_PACKAGES = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "libosmesa6",
    "glfw": "libglfw3 and a display",
}
_PROBE = """
import sys
backend = sys.argv[1]
if backend == "egl":
    from mujoco.egl import GLContext
else:
    from mujoco.osmesa import GLContext
context = GLContext(8, 8)
context.make_current()
context.free()
"""

_backend: str | None = None


def _install_hint() -> str:
    return (
        "install the Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) "
        "or libosmesa6 (OSMesa), e.g. `sudo apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6`"
    )


def _probe(backend: str) -> str | None:
    """None when ``backend`` can create an OpenGL context (tested in a child process), else its error."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE, backend],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired) as error:
        return str(error)
    if done.returncode == 0:
        return None
    lines = done.stderr.strip().splitlines()
    return lines[-1] if lines else f"exit status {done.returncode}"


# Packages that bundle an LLVM which crashes when loaded after Mesa's libLLVM; see the module docstring.
BEFORE_MESA = ("triton",)
TOO_LATE = (
    "{name} cannot be imported in this process: Mesa's libLLVM (loaded by EGL/OSMesa, e.g. by "
    "`import dm_control.suite` or a first render) is already loaded, and {name}'s own LLVM "
    "crashes the process when loaded after it; import worlds (or {name}) before dm_control "
    "and before rendering"
)


def mesa_llvm_loaded() -> bool:
    """True when Mesa's ``libLLVM`` is mapped into this process (Linux; False where there is no /proc)."""
    try:
        with open("/proc/self/maps") as maps:
            return any("libLLVM" in line for line in maps)
    except OSError:
        return False


class _Guard(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """On ``sys.meta_path`` (:func:`guard_imports`): the import of ``name`` raises ImportError
    (:data:`TOO_LATE`) when Mesa's libLLVM is loaded by then, and goes on as usual otherwise.

    A refused ``importlib.util.find_spec(name)`` still finds it, so libraries that check for it
    first (torch does) import it and take the ImportError as its absence.
    """

    def __init__(self, name: str) -> None:
        self.name, self.refused = name, False

    def find_spec(self, fullname, path=None, target=None):
        if fullname != self.name or not (self.refused or mesa_llvm_loaded()):
            return None  # its submodules import only after it
        self.refused = True
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        raise ImportError(TOO_LATE.format(name=self.name), name=self.name)


def _installed_not_imported(name: str) -> bool:
    if name in sys.modules:
        return False
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def guard_imports() -> None:
    """Guard the import of each of :data:`BEFORE_MESA` that is installed and not imported yet
    (:class:`_Guard`): run by ``import worlds``; it costs nothing until that import."""
    guarded = {f.name for f in sys.meta_path if isinstance(f, _Guard)}
    for name in BEFORE_MESA:
        if name not in guarded and _installed_not_imported(name):
            sys.meta_path.insert(0, _Guard(name))


def load_before_mesa() -> None:
    """Import each of :data:`BEFORE_MESA` that is installed and not imported yet, while Mesa's
    LLVM is not loaded (run by :func:`ensure_backend`, before a process's first context: about
    0.1 s and 80 MB for triton, in processes that render only). Where Mesa's LLVM is loaded
    already, its import is refused instead (:func:`guard_imports`)."""
    guard_imports()
    for name in BEFORE_MESA:
        if _installed_not_imported(name) and not mesa_llvm_loaded():
            with contextlib.suppress(ImportError):  # a broken install fails its own imports
                importlib.import_module(name)


def ensure_backend() -> str:
    """Choose the offscreen OpenGL backend for this process and return its name.

    Honours ``MUJOCO_GL`` when set (one of ``egl``, ``osmesa``, ``glfw``). When
    unset, tries ``egl`` then ``osmesa``, keeping the first that can actually create
    a context (checked in a child process, about 0.5 s, once per process), and sets
    ``os.environ["MUJOCO_GL"]`` (and ``PYOPENGL_PLATFORM``) so that this process and
    its children use it. Raises ``RuntimeError`` naming the Debian packages that
    provide the backends when neither works, and ``ValueError`` for an unknown
    ``MUJOCO_GL`` value.
    """
    global _backend
    load_before_mesa()
    if _backend is not None:
        return _backend
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        if chosen not in _ACCEPTED:
            raise ValueError(
                f"MUJOCO_GL={chosen!r} is not an offscreen backend this project supports; use one of {', '.join(_ACCEPTED)}"
            )
    else:
        platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
        if "OpenGL" in sys.modules and platform in BACKENDS:
            chosen = platform  # PyOpenGL is already bound to this platform.
        else:
            errors = {}
            for backend in BACKENDS:
                errors[backend] = _probe(backend)
                if errors[backend] is None:
                    chosen = backend
                    break
            if not chosen:
                detail = "; ".join(f"{name}: {error}" for name, error in errors.items())
                raise RuntimeError(
                    f"no offscreen OpenGL backend works ({detail}); {_install_hint()}"
                )
    os.environ["MUJOCO_GL"] = chosen
    if chosen in BACKENDS:
        os.environ.setdefault("PYOPENGL_PLATFORM", chosen)
    _backend = chosen
    return chosen


def _context_class(backend: str):
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
    except (ImportError, OSError, AttributeError) as error:
        raise RuntimeError(
            f"cannot load the {backend!r} OpenGL backend ({error}); it needs {_PACKAGES[backend]}; {_install_hint()}"
        ) from error
    # Only OffscreenCamera.close frees the context, always after MuJoCo's render context.
    return type(f"_Owned{GLContext.__name__}", (GLContext,), {"__del__": lambda self: None})


# Cameras still open, closed at interpreter exit while ctypes, PyOpenGL and the EGL
# display still exist. The hook is registered after the first context is made so that
# it runs before the backend's own exit hook (atexit runs hooks last-in first-out).
_open: weakref.WeakSet[OffscreenCamera] = weakref.WeakSet()
_exit_hook = False
# The process that made this process's first OpenGL context: another one's after a fork.
_gl_pid: int | None = None


def _close_all() -> None:
    for camera in list(_open):
        camera.close()


class OffscreenCamera:
    """Renders one camera of a MuJoCo model to an RGB image, without a window.

    Args:
        model: the ``mujoco.MjModel``; its offscreen buffer
            (``<visual><global offwidth offheight/>``, default 640x480) must be at
            least ``width`` x ``height``.
        data: the ``mujoco.MjData`` whose state :meth:`frame` shows.
        camera: the MJCF camera's name or id (0 <= id < model.ncam).
        height, width: image size in pixels, 1 up to the offscreen buffer size.

    Use :meth:`frame` each step and :meth:`close` when done (also at interpreter
    exit, so OSMesa prints no ctypes error). One OpenGL context per camera, created
    by the first :meth:`frame` in the process that renders (so a world made in one
    process and forked into workers before it renders, as Gymnasium's
    ``AsyncVectorEnv`` does, renders in each worker); the camera makes it current on
    each frame, so several cameras can share a thread.
    """

    def __init__(self, model, data, camera: str | int, height: int, width: int) -> None:
        import mujoco

        self._gl = None
        self._context = None
        for label, size, limit, attribute in (
            ("height", height, model.vis.global_.offheight, "offheight"),
            ("width", width, model.vis.global_.offwidth, "offwidth"),
        ):
            if not isinstance(size, (int, np.integer)) or not 1 <= size <= limit:
                raise ValueError(
                    f"OffscreenCamera: {label} must be an integer in [1, {limit}] (the model's <visual><global {attribute}>), got {size!r}"
                )
        if isinstance(camera, str):
            camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
            if camera_id < 0:
                names = [
                    mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i)
                    for i in range(model.ncam)
                ]
                raise ValueError(
                    f"OffscreenCamera: the model has no camera {camera!r}; its cameras are: {', '.join(map(str, names)) or '(none)'}"
                )
        elif isinstance(camera, (int, np.integer)) and 0 <= camera < model.ncam:
            camera_id = int(camera)
        else:
            raise ValueError(
                f"OffscreenCamera: camera must be a camera name or an id in [0, {model.ncam}), got {camera!r}"
            )

        self.model, self.data = model, data
        self.height, self.width = int(height), int(width)
        self.backend = ensure_backend()
        self._mujoco = mujoco
        self.camera_id = camera_id
        self._closed = False
        # The process that made the OpenGL context (None until the first frame).
        self._pid: int | None = None

    def _open_context(self) -> None:
        """Create the OpenGL and MuJoCo render contexts in this process (on the first frame)."""
        global _gl_pid, _exit_hook
        mujoco, model = self._mujoco, self.model
        context_class = _context_class(self.backend)
        try:
            self._gl = context_class(self.width, self.height)
            self._gl.make_current()
        except Exception as error:
            raise RuntimeError(
                f"cannot create an {self.backend!r} OpenGL context ({error}); {_install_hint()}"
            ) from error
        if not _exit_hook:
            atexit.register(_close_all)
            _exit_hook = True
        self._pid = os.getpid()
        if _gl_pid is None:
            _gl_pid = self._pid
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=max(100, 2 * model.ngeom))
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.camera_id
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._buffer = np.empty((self.height, self.width, 3), dtype=np.uint8)
        _open.add(self)

    @property
    def closed(self) -> bool:
        return self._closed

    def frame(self) -> np.ndarray:
        """The camera's view of ``data`` now: a new uint8 array of shape (height, width, 3), row 0 at the top.

        The first frame creates the OpenGL context, in the calling process. A camera
        whose context was made in another process (this one was forked after it
        rendered) cannot render here: ``RuntimeError``, rather than the hang an
        inherited context causes.
        """
        if self._closed:
            raise RuntimeError("OffscreenCamera.frame() called after close()")
        here = os.getpid()
        if self._pid != here:
            # The process this one was forked from, when that one had rendered.
            parent = self._pid or (_gl_pid if _gl_pid != here else None)
            if parent is not None:
                raise RuntimeError(
                    f"OffscreenCamera: process {here} was forked from process {parent} "
                    "after that one had rendered, and an OpenGL context cannot be used or made "
                    "in a forked copy (it hangs). Make and render the worlds in the workers "
                    "only, or start the workers with the 'spawn' context (e.g. "
                    "gymnasium.make_vec(..., vector_kwargs={'context': 'spawn'}))"
                )
            self._open_context()
        mujoco = self._mujoco
        self._gl.make_current()
        mujoco.mjv_updateScene(
            self.model,
            self.data,
            self._option,
            None,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scene,
        )
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._buffer, None, self._rect, self._context)
        return self._buffer[::-1].copy()  # OpenGL's rows start at the bottom.

    def close(self) -> None:
        """Free the OpenGL context and MuJoCo's render context. Safe to call twice.

        In a process forked from the one that rendered, the inherited contexts are
        dropped without being freed (freeing them there can hang).
        """
        self._closed = True
        if self._pid is not None and self._pid != os.getpid():
            self._context = self._gl = None
            _open.discard(self)
            return
        if self._context is not None:
            if self._gl is not None:
                with self._gl.as_current():
                    self._context.free()
            else:
                self._context.free()
            self._context = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None
        _open.discard(self)

    def __enter__(self) -> OffscreenCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
