"""The vectorised sphere block writes exactly what mjv_initGeom (through GeomWriter) writes."""

import mujoco
import numpy as np

from plumesim.render.geoms import GeomWriter, SphereBlock

_SCENE_XML = "<mujoco><worldbody><geom type='box' size='1 1 1'/><geom type='sphere' size='0.5' pos='3 0 0'/></worldbody></mujoco>"


def _scene(maxgeom=64):
    model = mujoco.MjModel.from_xml_string(_SCENE_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    scene = mujoco.MjvScene(model, maxgeom=maxgeom)
    return model, data, scene


def _update(model, data, scene):
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, mujoco.MjvCamera(), mujoco.mjtCatBit.mjCAT_ALL, scene)


def _geom_tuple(g):
    """Every field a geom's drawing depends on, flat (both paths round the same doubles to float32)."""
    fields = (g.pos, g.size, g.rgba, g.mat.ravel())
    return (g.type, g.category, g.objtype, g.objid, g.matid, g.dataid, g.emission, *(float(v) for f in fields for v in f))


def test_sphere_block_writes_what_mjv_initGeom_writes(rng):
    n = 20
    pos = rng.uniform(-5, 5, (n, 3))
    radius = rng.uniform(0.1, 1.0, n)
    rgba = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    model, data, fast = _scene()
    _, _, ref = _scene()
    block = SphereBlock(fast, emission=0.35)
    for frame in range(3):  # slots initialised on the first frame, rewritten in place afterwards
        pos_f, rgba_f = pos + frame, rgba[::-1].copy() if frame % 2 else rgba
        for scene in (fast, ref):
            _update(model, data, scene)
        assert block.write(pos_f, radius, rgba_f) == n
        writer = GeomWriter(ref)
        writer.shapes(mujoco.mjtGeom.mjGEOM_SPHERE, pos_f, np.repeat(radius[:, None], 3, axis=1), rgba_f, emission=0.35)
        # Something else after the block (markers): it takes the slots after the spheres.
        for scene in (fast, ref):
            GeomWriter(scene).connector(mujoco.mjtGeom.mjGEOM_LINE, 2.0, (0, 0, 0), (1, 1, 1), (1, 0, 0, 1))
        assert fast.ngeom == ref.ngeom == 2 + n + 1
        for i in range(fast.ngeom):
            assert _geom_tuple(fast.geoms[i]) == _geom_tuple(ref.geoms[i]), (frame, i)
    # More spheres than last time: the slots the marker used become spheres again.
    _update(model, data, fast)
    _update(model, data, ref)
    more = np.vstack([pos, pos[:3] + 10.0])
    block.write(more, np.r_[radius, radius[:3]], np.vstack([rgba, rgba[:3]]))
    GeomWriter(ref).shapes(
        mujoco.mjtGeom.mjGEOM_SPHERE,
        more,
        np.repeat(np.r_[radius, radius[:3]][:, None], 3, axis=1),
        np.vstack([rgba, rgba[:3]]),
        emission=0.35,
    )
    for i in range(fast.ngeom):
        assert _geom_tuple(fast.geoms[i]) == _geom_tuple(ref.geoms[i]), i


def test_sphere_block_stops_at_a_full_scene(rng):
    model, data, scene = _scene(maxgeom=10)
    _update(model, data, scene)
    block = SphereBlock(scene)
    assert block.write(rng.uniform(size=(50, 3)), np.ones(50), np.ones((50, 4), np.float32)) == 8
    assert scene.ngeom == 10
