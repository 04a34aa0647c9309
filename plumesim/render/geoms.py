"""Writing user geoms into a ``mjvScene``: one at a time (:class:`GeomWriter`), or thousands of spheres at once (:class:`SphereBlock`).

Both mark their geoms as decorations of no model object, which ``mjv_initGeom`` leaves unset in
MuJoCo 4.0. ``SphereBlock`` is checked against ``GeomWriter`` (its reference) in
tests/plumesim/test_render_geoms.py.
"""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np

__all__ = ["GeomWriter", "SphereBlock", "GEOM"]

GEOM = mujoco.mjtGeom
_EYE = np.eye(3).ravel()
_NO_SIZE = np.zeros(3)
_WHITE = np.ones(4, dtype=np.float32)


_DECOR = int(mujoco.mjtCatBit.mjCAT_DECOR)
_UNKNOWN = int(mujoco.mjtObj.mjOBJ_UNKNOWN)


def _init_geom(geom, kind, size, pos, mat, rgba, emission: float) -> None:
    """``mjv_initGeom``, plus the fields it leaves as they were (MuJoCo 4.0): a decoration, of no model object."""
    mujoco.mjv_initGeom(geom, kind, size, pos, mat, rgba)
    geom.category = _DECOR
    geom.objtype = _UNKNOWN
    geom.objid = -1
    geom.segid = -1
    geom.emission = emission


class GeomWriter:
    """Appends user geoms to a ``mjvScene`` until it is full (then silently stops: the caller sized it)."""

    def __init__(self, scene):
        self.scene = scene
        self.geoms = scene.geoms
        self.dropped = 0

    def _next(self):
        scene = self.scene
        if scene.ngeom >= scene.maxgeom:
            self.dropped += 1
            return None
        g = self.geoms[scene.ngeom]
        scene.ngeom += 1
        return g

    def shapes(self, kind, positions, sizes, rgba, emission: float = 0.0) -> None:
        """One geom of ``kind`` per row of ``positions`` with per-row ``sizes`` (n, 3) and ``rgba`` (n, 4)."""
        for i in range(len(positions)):
            g = self._next()
            if g is None:
                return
            _init_geom(g, kind, sizes[i], positions[i], _EYE, rgba[i], emission)

    def connector(self, kind, width: float, a, b, rgba, emission: float = 0.0) -> None:
        g = self._next()
        if g is None:
            return
        _init_geom(g, kind, _NO_SIZE, _NO_SIZE, _EYE, np.asarray(rgba, dtype=np.float32), emission)
        mujoco.mjv_connector(g, kind, width, np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def spheres(self, positions, radius: float, rgba, emission: float = 0.0) -> None:
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        n = len(positions)
        self.shapes(GEOM.mjGEOM_SPHERE, positions, np.full((n, 3), radius), np.tile(np.float32(rgba), (n, 1)), emission)


class SphereBlock:
    """Many spheres written into a scene at once, through strided NumPy views of its geom array.

    ``mjv_initGeom`` costs about 1.5 us a geom from Python, which for thousands of particles per
    view and frame is most of the CPU's share of a frame. A block initialises each of its slots
    once (sphere, identity orientation, ``emission``) and afterwards writes only the positions,
    sizes and colours, vectorised. The fields' offsets and the stride come from the bindings' own
    views of ``geoms[0]`` and ``geoms[1]``, not from an assumed struct layout. The slots stay
    initialised while the model's own geoms (written first by ``mjv_updateScene``) keep their
    count; anything after the block in a frame (markers, trail) is re-initialised as needed.
    """

    def __init__(self, scene, emission: float = 0.0):
        g = scene.geoms
        if len(g) < 2:
            raise ValueError("SphereBlock needs a scene with room for at least 2 geoms")
        self._scene = scene
        self._geoms = g
        self.emission = float(emission)
        stride = g[1].pos.ctypes.data - g[0].pos.ctypes.data
        fields = {name: getattr(g[0], name).ctypes.data for name in ("size", "pos", "rgba")}
        base = min(fields.values())
        end = g[-1].rgba.ctypes.data + 4 * 4
        self._memory = (ctypes.c_char * (end - base)).from_address(base)  # the scene owns it; self._scene keeps it alive
        raw = np.frombuffer(self._memory, dtype=np.uint8)

        def view(name: str, width: int) -> np.ndarray:
            return np.ndarray((len(g), width), np.float32, buffer=raw, offset=fields[name] - base, strides=(stride, 4))

        self.size, self.pos, self.rgba = view("size", 3), view("pos", 3), view("rgba", 4)
        self._ready = (0, 0)  # slots [a, b) hold this block's initialised spheres

    def write(self, positions, radii, rgba) -> int:
        """Append ``len(positions)`` spheres (as many as fit) of ``radii`` and ``rgba`` (n, 4); returns how many."""
        scene = self._scene
        start = int(scene.ngeom)
        n = min(len(positions), int(scene.maxgeom) - start)
        a, b = self._ready
        first = b if a == start else start  # the model's geom count moved: initialise every slot again
        for i in range(first, start + n):
            _init_geom(self._geoms[i], GEOM.mjGEOM_SPHERE, _NO_SIZE, _NO_SIZE, _EYE, _WHITE, self.emission)
        self.pos[start : start + n] = positions[:n]
        self.size[start : start + n] = np.asarray(radii, dtype=np.float32)[:n, None]
        self.rgba[start : start + n] = rgba[:n]
        scene.ngeom = start + n
        # What follows in this frame overwrites the slots after these: they are no longer spheres.
        self._ready = (start, start + n)
        return n
