"""The off-screen OpenGL backend of the videos: choosing it, starting it, and saying clearly why it did not start.

MuJoCo picks its OpenGL platform from ``MUJOCO_GL`` when it is first imported, so
:func:`select_backend` must run before anything imports MuJoCo (the video script calls it on
its first lines). This module therefore imports MuJoCo only inside its functions.

dm_control would start its headless backend when imported; ``tasks`` defers it to the first frame
(plumesim.deferred_gl), and a process that renders and learns loads triton before this module
starts a context (:func:`plumesim.deferred_gl.load_before_mesa`): a process that never renders
never loads Mesa, whatever ``MUJOCO_GL`` says.

Every way a backend fails to start (no libEGL, no EGL device, ``MUJOCO_EGL_DEVICE_ID`` out of
range, ``PYOPENGL_PLATFORM`` set to another platform, no libOSMesa, an invalid ``MUJOCO_GL``, a
context MuJoCo cannot use) becomes one :class:`RenderBackendError` that names the backend, the
reason and the alternatives, so a front end prints three lines instead of a traceback.
"""

from __future__ import annotations

import ctypes.util
import dataclasses
import functools
import os
import warnings

from plumesim.deferred_gl import defer_dm_control_rendering, load_before_mesa

__all__ = [
    "DEFAULT_BACKEND",
    "SOFTWARE_RENDERERS",
    "GLInfo",
    "RenderBackendError",
    "select_backend",
    "current_backend",
    "check_backend_name",
    "import_renderers",
    "probe_backend",
    "open_renderer",
]

DEFAULT_BACKEND = "egl"
"""Headless rendering through EGL: a GPU's driver where there is one, Mesa's llvmpipe otherwise."""

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "swiftshader", "software rasterizer")
"""Substrings of GL_RENDERER that mean the frames are drawn by the CPU."""

_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa"}

_PROBE_XML = '<mujoco><worldbody><geom type="sphere" size="1"/></worldbody></mujoco>'


class RenderBackendError(RuntimeError):
    """The OpenGL backend named by MUJOCO_GL could not give MuJoCo an off-screen context.

    Its message says why and lists the alternatives.

    Args:
        backend: the value of MUJOCO_GL.
        reason: why it did not start, in one line.
    """

    def __init__(self, backend: str, reason: str):
        self.backend = backend
        """The MUJOCO_GL value that failed."""
        self.reason = reason
        """Why it failed."""
        super().__init__(
            f"cannot render off-screen with MUJOCO_GL={backend}: {reason}\n"
            "alternatives: MUJOCO_GL=egl (headless: a GPU's EGL driver, or Mesa's llvmpipe on the CPU, "
            "apt-get install libegl1 libegl-mesa0), MUJOCO_GL=osmesa (software rendering, needs libOSMesa: "
            "apt-get install libosmesa6), or a machine with a GPU (MUJOCO_EGL_DEVICE_ID picks among its EGL devices)"
        )


@dataclasses.dataclass(frozen=True)
class GLInfo:
    """Which OpenGL implementation draws the frames."""

    backend: str
    """MUJOCO_GL as MuJoCo read it."""
    vendor: str
    """GL_VENDOR."""
    renderer: str
    """GL_RENDERER: 'llvmpipe (...)' is Mesa's software rasterizer, not a GPU."""
    version: str
    """GL_VERSION."""

    @property
    def software(self) -> bool:
        """True when GL_RENDERER names a CPU rasterizer."""
        name = self.renderer.lower()
        return any(s in name for s in SOFTWARE_RENDERERS)

    def describe(self) -> str:
        """The backend and the OpenGL that draws, in one line.

        Returns:
            The line.
        """
        kind = "software rendering on the CPU" if self.software else "hardware rendering"
        return f"MUJOCO_GL={self.backend}: GL_RENDERER {self.renderer!r}, GL_VERSION {self.version!r} ({kind})"


def select_backend(default: str = DEFAULT_BACKEND) -> str:
    """Set ``MUJOCO_GL`` unless the user chose a backend.

    Call it before MuJoCo is imported (MuJoCo reads the variable once, on import).

    Args:
        default: the backend set where ``MUJOCO_GL`` is not.

    Returns:
        The backend to be used.
    """
    return os.environ.setdefault("MUJOCO_GL", default)


OFFSCREEN_BACKENDS = ("egl", "osmesa")
"""The values of MUJOCO_GL that render without a display."""

NO_RENDERING = ("disable", "disabled", "off", "false", "0")
"""dm_control's and MuJoCo's values for "no OpenGL at all": a script that never renders may run with them."""


def check_backend_name(*, renders: bool = True) -> str:
    """Check that MuJoCo and dm_control can be imported with ``MUJOCO_GL`` as set.

    Imports nothing: it checks the value (dm_control takes it exactly, in lower case, so
    ``EGL`` or `` egl`` fails at import), and that ``egl`` / ``osmesa`` find their library. It
    does not start a context (:func:`probe_backend` does).

    Args:
        renders: the caller renders; False (a script that never renders) also accepts
            :data:`NO_RENDERING`.

    Returns:
        The backend, ``"glfw"`` where ``MUJOCO_GL`` is not set.

    Raises:
        RenderBackendError: a value they do not accept, or a backend whose library is missing.
    """
    raw = os.environ.get("MUJOCO_GL")
    if raw is None:
        return "glfw"
    usable = ("egl", "osmesa", "glfw") + (() if renders else NO_RENDERING)
    if raw not in usable:
        if raw in NO_RENDERING:
            reason = "it switches rendering off; a script that renders needs egl, osmesa or glfw"
        else:
            near = raw.strip().lower()
            hint = f" (they read it exactly as written: did you mean {near!r}?)" if near in usable else ""
            reason = f"not a value MuJoCo and dm_control accept{hint}; use one of {', '.join(usable)}"
        raise RenderBackendError(raw, reason)
    library = _LIBRARY.get(raw)
    if library is not None and ctypes.util.find_library(library) is None:
        raise RenderBackendError(raw, f"lib{library} was not found")
    return raw


def current_backend() -> str:
    """The backend MuJoCo uses in this process.

    Returns:
        ``MUJOCO_GL`` in lower case; an empty one reads as MuJoCo's default, ``"glfw"``.
    """
    return os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"


def _reason(backend: str, exc: BaseException) -> str:
    """The cause of a failed start in one line, with what is missing where that can be told."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    library = _LIBRARY.get(backend)
    if backend == "glfw":
        text = f"glfw opens a window and needs a display; off-screen rendering uses egl or osmesa ({type(exc).__name__}: {text})"
    elif library is not None and ctypes.util.find_library(library) is None:
        text = f"lib{library} was not found ({type(exc).__name__}: {text})"
    else:
        text = f"{type(exc).__name__}: {text}"
    return text


def import_renderers() -> None:
    """Import MuJoCo (and so its OpenGL module) and dm_control's.

    Starts no backend: dm_control's is deferred to its first frame
    (plumesim.deferred_gl.defer_dm_control_rendering), MuJoCo's starts when a renderer is made. A
    script that builds dm_control tasks calls this before importing them, so that a value MuJoCo
    refuses on import is told in one line.

    Raises:
        RenderBackendError: the import failed, saying why.
    """
    _import_mujoco()
    backend = current_backend()
    try:
        defer_dm_control_rendering()
    except (RuntimeError, ImportError, OSError, AttributeError) as exc:
        raise RenderBackendError(backend, _reason(backend, exc)) from None


def _import_mujoco():
    backend = current_backend()
    try:
        import mujoco
    except (RuntimeError, ImportError, OSError, AttributeError) as exc:
        raise RenderBackendError(backend, _reason(backend, exc)) from None
    return mujoco


def open_renderer(model, width_px: int, height_px: int, *, max_geom: int = 10_000):
    """Open a ``mujoco.Renderer`` of a model.

    Args:
        model: the ``MjModel``; its off-screen buffer (``vis.global_.offwidth/offheight``) must
            hold the size. Pass a copy of a simulation's model to change it without touching the
            simulation.
        width_px: the frame's width.
        height_px: the frame's height.
        max_geom: room for geoms in the scene.

    Returns:
        The renderer.

    Raises:
        ValueError: the size does not fit the model's off-screen buffer.
        RenderBackendError: the backend cannot start, saying why.
    """
    mujoco = _import_mujoco()
    backend = current_backend()
    load_before_mesa()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # glfw warns before it fails; the error below says it all
            return mujoco.Renderer(model, height=height_px, width=width_px, max_geom=max_geom)
    except ValueError:
        raise  # the size does not fit the model's off-screen buffer: a caller's error, not the backend's
    except Exception as exc:  # noqa: BLE001 - each platform fails in its own exception type (module docstring)
        raise RenderBackendError(backend, _reason(backend, exc)) from None


def gl_strings() -> tuple[str, str, str]:
    """The strings of the OpenGL context current on this thread.

    Returns:
        ``(GL_VENDOR, GL_RENDERER, GL_VERSION)``.
    """
    from OpenGL import GL

    def text(name) -> str:
        value = GL.glGetString(name)
        return value.decode(errors="replace") if value else "unknown"

    return text(GL.GL_VENDOR), text(GL.GL_RENDERER), text(GL.GL_VERSION)


@functools.cache
def probe_backend() -> GLInfo:
    """Start the backend once on a one-sphere model, render a frame, and say which OpenGL drew it.

    Cached after a success.

    Returns:
        The backend and its GL_VENDOR, GL_RENDERER and GL_VERSION.

    Raises:
        RenderBackendError: the backend cannot start.
    """
    mujoco = _import_mujoco()
    backend = current_backend()
    model = mujoco.MjModel.from_xml_string(_PROBE_XML)
    renderer = open_renderer(model, 16, 16, max_geom=10)
    try:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        renderer.update_scene(data)
        renderer.render()
        vendor, name, version = gl_strings()
    except RenderBackendError:
        raise
    except Exception as exc:  # noqa: BLE001 - same reason as open_renderer
        raise RenderBackendError(backend, _reason(backend, exc)) from None
    finally:
        renderer.close()
    return GLInfo(backend=backend, vendor=vendor, renderer=name, version=version)
