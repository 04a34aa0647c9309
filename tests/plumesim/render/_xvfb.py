"""A virtual X display for the viewer's tests: Xvfb started and stopped, windows found, keys sent, windows closed.

Through libX11 and libXtst (ctypes), which Xvfb's machines have; a screenshot through Pillow's XCB grab.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import subprocess
import time

import numpy as np

XVFB = shutil.which("Xvfb")

_ClientMessage = 33


class _XClientMessageEvent(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("serial", ctypes.c_ulong),
        ("send_event", ctypes.c_int),
        ("display", ctypes.c_void_p),
        ("window", ctypes.c_ulong),
        ("message_type", ctypes.c_ulong),
        ("format", ctypes.c_int),
        ("data", ctypes.c_long * 5),
    ]


class _XEvent(ctypes.Union):
    _fields_ = [("xclient", _XClientMessageEvent), ("pad", ctypes.c_long * 24)]


class VirtualDisplay:
    """Xvfb on a display number it picks itself (``-displayfd``); ``name`` is ``':N'``."""

    def __init__(self, width: int = 1280, height: int = 1024):
        read, write = os.pipe()
        self.proc = subprocess.Popen(
            [XVFB, "-displayfd", str(write), "-screen", "0", f"{width}x{height}x24", "-nolisten", "tcp"],
            pass_fds=(write,),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(write)
        with os.fdopen(read) as f:
            number = f.readline().strip()
        if not number:
            self.proc.kill()
            raise RuntimeError("Xvfb did not start")
        self.name = f":{number}"
        self._x11 = ctypes.CDLL(ctypes.util.find_library("X11"))
        self._xtst = ctypes.CDLL(ctypes.util.find_library("Xtst"))
        x = self._x11
        x.XOpenDisplay.restype = ctypes.c_void_p
        x.XOpenDisplay.argtypes = [ctypes.c_char_p]
        x.XDefaultRootWindow.restype = ctypes.c_ulong
        x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
        x.XInternAtom.restype = ctypes.c_ulong
        x.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
        x.XQueryTree.argtypes = (
            [ctypes.c_void_p, ctypes.c_ulong]
            + [ctypes.POINTER(ctypes.c_ulong)] * 2
            + [ctypes.POINTER(ctypes.POINTER(ctypes.c_ulong)), ctypes.POINTER(ctypes.c_uint)]
        )
        x.XFetchName.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.POINTER(ctypes.c_char_p)]
        x.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.POINTER(_XEvent)]
        x.XFlush.argtypes = [ctypes.c_void_p]
        x.XSync.argtypes = [ctypes.c_void_p, ctypes.c_int]
        x.XCloseDisplay.argtypes = [ctypes.c_void_p]
        x.XStringToKeysym.restype = ctypes.c_ulong
        x.XStringToKeysym.argtypes = [ctypes.c_char_p]
        x.XKeysymToKeycode.restype = ctypes.c_ubyte
        x.XKeysymToKeycode.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
        self._xtst.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
        self._display = None
        for _ in range(50):
            self._display = x.XOpenDisplay(self.name.encode())
            if self._display:
                break
            time.sleep(0.1)
        if not self._display:
            self.close()
            raise RuntimeError(f"cannot open the display {self.name}")

    def windows(self) -> dict[int, str]:
        """The root window's children that have a name: {window: name}."""
        x = self._x11
        root, parent = ctypes.c_ulong(), ctypes.c_ulong()
        children, n = ctypes.POINTER(ctypes.c_ulong)(), ctypes.c_uint()
        x.XQueryTree(
            self._display,
            x.XDefaultRootWindow(self._display),
            ctypes.byref(root),
            ctypes.byref(parent),
            ctypes.byref(children),
            ctypes.byref(n),
        )
        out = {}
        for i in range(n.value):
            name = ctypes.c_char_p()
            if x.XFetchName(self._display, children[i], ctypes.byref(name)) and name.value:
                out[children[i]] = name.value.decode(errors="replace")
        return out

    def close_window(self, window: int) -> None:
        """Ask ``window`` to close, as a window manager's close button does (WM_DELETE_WINDOW)."""
        x = self._x11
        event = _XEvent()
        event.xclient.type = _ClientMessage
        event.xclient.window = window
        event.xclient.message_type = x.XInternAtom(self._display, b"WM_PROTOCOLS", False)
        event.xclient.format = 32
        event.xclient.data[0] = x.XInternAtom(self._display, b"WM_DELETE_WINDOW", False)
        x.XSendEvent(self._display, window, False, 0, ctypes.byref(event))
        x.XSync(self._display, False)

    def press(self, key: str) -> None:
        """Press and release ``key`` (an X keysym name: ``'c'``, ``'space'``) in the focused window."""
        x = self._x11
        code = x.XKeysymToKeycode(self._display, x.XStringToKeysym(key.encode()))
        for down in (True, False):
            self._xtst.XTestFakeKeyEvent(self._display, code, down, 0)
            x.XSync(self._display, False)
            time.sleep(0.05)

    def grab(self) -> np.ndarray:
        """The screen as an (H, W, 3) uint8 array."""
        from PIL import ImageGrab

        return np.asarray(ImageGrab.grab(xdisplay=self.name).convert("RGB"))

    def close(self) -> None:
        if self._display:
            self._x11.XCloseDisplay(self._display)
            self._display = None
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
