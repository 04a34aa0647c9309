"""OpenGL started when a frame is asked for, not when a library is imported.

dm_control starts its headless backend (EGL or OSMesa: Mesa and its LLVM, on a machine without a
GPU) when it is *imported*, so with ``MUJOCO_GL=egl`` every process that builds a task would hold
an EGL display whether it draws or not, and a library loaded afterwards that carries its own LLVM
(triton, which a PyTorch optimizer imports) dies in its static initialisers against Mesa's.
:func:`defer_dm_control_rendering` (``tasks`` calls it before it imports dm_control) imports
dm_control's OpenGL module without starting its backend; the backend starts with the first frame
dm_control is asked to draw. plumesim's own frames (plumesim.render.renderer, the viewer) go through
MuJoCo's contexts, which start when a renderer is made (plumesim.render.backend.open_renderer),
after :func:`load_before_mesa`. A process that never renders therefore never loads Mesa, whatever
``MUJOCO_GL`` says; one that renders and learns loads triton first, and in that order the two LLVMs
live side by side.

Importing this module imports neither MuJoCo nor dm_control.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys

__all__ = ["HEADLESS_BACKENDS", "defer_dm_control_rendering", "load_before_mesa"]


HEADLESS_BACKENDS = ("egl", "osmesa")
"""The values of ``MUJOCO_GL`` for which dm_control would start Mesa (or a GPU's driver) on import."""


class _DeferredDmControlContext:
    """dm_control's ``_render.Renderer`` until its first use: the backend named by ``MUJOCO_GL`` is
    started then (dm_control's module re-run with it), and the context made by it."""

    def __init__(self, module, backend: str):
        self.module = module
        self.backend = backend

    def __call__(self, *args, **kwargs):
        load_before_mesa()
        saved = os.environ.get("MUJOCO_GL")
        os.environ["MUJOCO_GL"] = self.backend
        try:
            importlib.reload(self.module)  # dm_control's own selection, now with the backend: starts it
        finally:
            _restore("MUJOCO_GL", saved)
        return self.module.Renderer(*args, **kwargs)


def _restore(name: str, value: str | None) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value


def load_before_mesa() -> bool:
    """Import triton now if PyTorch is imported and triton installed, before an OpenGL context starts.

    triton's library carries its own LLVM; loaded after Mesa's (which a software or Mesa-driven
    context brings in) its static initialisers write into Mesa's LLVM and the process dies with a
    segmentation fault; loaded first, both work. PyTorch imports triton when an optimizer is
    made, so a process that renders a frame and then trains would crash: importing it first
    costs about a second, once, and only in a process that holds PyTorch.

    Returns:
        True when triton was imported here.
    """
    if "torch" not in sys.modules or "triton" in sys.modules or importlib.util.find_spec("triton") is None:
        return False
    try:
        import triton  # noqa: F401
    except ImportError:
        return False
    return True


def defer_dm_control_rendering() -> bool:
    """Import dm_control's OpenGL module (``dm_control._render``) without starting a headless backend.

    With ``MUJOCO_GL`` one of :data:`HEADLESS_BACKENDS`, dm_control would open its EGL display
    (or load OSMesa) when imported; here it is imported as if rendering were off, and its
    ``Renderer`` replaced by one that starts the named backend when dm_control first makes a
    context (``physics.render()``). ``BACKEND`` and ``USING_GPU`` keep what dm_control would have
    set. Other values (glfw, unset, off) start nothing on import and are left to dm_control.

    Call it before anything imports dm_control: once dm_control's OpenGL module is imported the
    backend it chose has started, and this changes nothing.

    Returns:
        True when the backend's start was deferred, False when there was nothing to defer.
    """
    if "dm_control._render" in sys.modules:
        return False
    wanted = os.environ.get("MUJOCO_GL")
    if wanted not in HEADLESS_BACKENDS or importlib.util.find_spec("dm_control") is None:
        return False
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import dm_control._render as gl  # with rendering off it imports only its constants
    finally:
        _restore("MUJOCO_GL", wanted)
    gl.BACKEND = wanted
    gl.USING_GPU = wanted == "egl"
    gl.Renderer = _DeferredDmControlContext(gl, wanted)
    return True
