"""What a plume move keeps between moves (plumesim.fields._plume_flow, the amplitudes, the step keys): the
same bits as working it out afresh at every move, and refreshed whenever what it came from changes."""

import copy

import numpy as np
import pytest

from plumesim.fields import _plume_kernels as K
from plumesim.fields._flow_kernels import cell_corners
from plumesim.fields._plume_flow import FlowReader, flow_terms
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import FrozenFlow, MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume
from plumesim.fields.spinup import SPIN_UP_SALT

SMALL_FLOW = dict(x_range_m=(-100.0, 300.0), y_range_m=(-150.0, 150.0), warm_up_s=50.0)
CFG = PlumeConfig(release_rate=200.0, update_interval_s=0.5)


class GridOnlyFlow:
    """A current with ``grid()`` and no ``grid_version``: the plume works its grid out afresh at every move."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self, rng):
        self.inner.reset(rng)

    def step(self, t, dt):
        self.inner.step(t=t, dt=dt)

    def sample(self, points):
        return self.inner.sample(points)

    def grid(self):
        return self.inner.grid()


class StuckVersion(MeanderingFlow):
    """A meandering current whose ``grid_version`` never changes: the version is what refreshes the terms."""

    @property
    def grid_version(self):
        return 0

    @grid_version.setter
    def grid_version(self, value):
        pass


def _state(plume):
    return plume.positions.tobytes(), plume.ages.tobytes(), plume.n_particles


def _fly(plume, moves, dts=(0.5,)):
    for k in range(moves):
        plume.step(dts[k % len(dts)])
        plume.sample(np.array([[20.0 + k, 0.5, -10.0], [20.0 + k, -0.5, -10.0]]))  # the near set gathers too
    return _state(plume)


@pytest.mark.parametrize("timestep_s", [0.5, 2.0])  # the grid changes at every move / every fourth
def test_a_changing_grid_gives_the_particles_of_a_grid_read_at_every_move(seed, timestep_s):
    def flow(cls=MeanderingFlow):
        return cls(MeanderingFlowConfig.dynamic(timestep_s=timestep_s, **SMALL_FLOW), seed=seed)

    kept = _fly(LagrangianPlume(CFG, flow(), seed=seed), 40)
    afresh = _fly(LagrangianPlume(CFG, GridOnlyFlow(flow()), seed=seed), 40)
    assert kept == afresh
    # the test sees a stale grid: a flow whose version never changes keeps its first terms, and drifts away
    assert _fly(LagrangianPlume(CFG, flow(StuckVersion), seed=seed), 40) != afresh


def test_the_terms_are_refreshed_for_another_flow_a_reset_and_a_flow_without_a_version(seed):
    cfg = MeanderingFlowConfig.dynamic(**SMALL_FLOW)
    a, b = MeanderingFlow(cfg, seed=seed), MeanderingFlow(cfg, seed=seed + 1)
    source = np.array(PlumeConfig().source, dtype=float)
    reader = FlowReader(source)
    first = reader.terms(a)
    assert reader.terms(a) is first  # kept while the version holds
    assert b.grid_version == a.grid_version and reader.terms(b).grid is b.grid()  # another flow: its own
    again = reader.terms(a)
    version = a.grid_version
    a.reset(np.random.default_rng(seed + 2))  # a new realisation: a new version
    assert a.grid_version != version
    after = reader.terms(a)
    assert after is not again and after.grid is a.grid()
    assert after.source_velocity.tobytes() == a.grid().sample(source)[0].tobytes()
    plain = GridOnlyFlow(a)
    assert reader.terms(plain) is not reader.terms(plain)  # no version: worked out at every move


def _flows(seed):
    current = MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL_FLOW), seed=seed)
    snapshot = current.freeze()
    velocity = snapshot.grid().velocity.copy()
    velocity[..., 2] = 0.01  # a vertical part: MODE_GRID
    tilted = FrozenFlow(snapshot.grid()._replace(velocity=velocity))
    return {
        "level": UniformFlow((0.4, 0.1, 0.0)),
        "rising": UniformFlow((0.4, 0.0, 0.02)),
        "meander": current,
        "frozen": snapshot,
        "tilted": tilted,
    }


@pytest.mark.parametrize("name", ["level", "rising", "meander", "frozen", "tilted"])
def test_flow_terms_are_the_arguments_the_move_passed_before(seed, name):
    flow = _flows(seed)[name]
    source = np.array([1.0, 2.0, -10.0])
    t = flow_terms(flow, source)
    grid = flow.grid()
    assert t.grid is grid
    if name in ("level", "rising"):
        assert t.mode == K.MODE_UNIFORM and t.uvel.tobytes() == grid.velocity[0, 0].tobytes()
        assert t.source_velocity is t.uvel and t.uniform is t.uvel
    else:
        assert t.mode == (K.MODE_GRID if name == "tilted" else K.MODE_PLANAR) and t.uniform is None
        corners = cell_corners(grid.velocity, t.mode == K.MODE_PLANAR)
        assert t.corners.tobytes() == corners.tobytes() and t.uvel.tobytes() == np.zeros(3).tobytes()
        assert t.gridp.tobytes() == np.array([grid.x0, grid.y0, 1.0 / grid.dx, 1.0 / grid.dy]).tobytes()
        assert t.source_velocity.tobytes() == grid.sample(source)[0].tobytes()


def test_a_flow_without_a_grid_has_no_terms():
    class SampleOnly:
        def sample(self, points):
            return np.zeros((len(points), 3))

    t = flow_terms(SampleOnly(), np.zeros(3))
    assert t.grid is None and t.mode == K.MODE_ROWS and t.source_velocity is None


def test_the_meandering_grid_is_one_object_per_grid_step_and_its_copy_reads_its_own_buffer(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.dynamic(timestep_s=2.0, **SMALL_FLOW), seed=seed)
    grid, version = flow.grid(), flow.grid_version
    flow.step(t=0.0, dt=1.0)  # no grid step yet
    assert flow.grid() is grid and flow.grid_version == version
    flow.step(t=1.0, dt=1.0)
    assert flow.grid() is not grid and flow.grid_version == version + 1
    assert flow.grid().velocity is flow._velocity and grid.velocity is not flow._velocity
    twin = copy.deepcopy(flow)  # a PlumeView's current
    assert twin.grid().velocity is twin._velocity
    for k in range(5):
        flow.step(t=2.0 + k, dt=1.0)
        twin.step(t=2.0 + k, dt=1.0)
        assert twin.grid().velocity.tobytes() == flow.grid().velocity.tobytes()


def test_uniform_and_frozen_grids_are_read_only():
    for flow in (UniformFlow(), UniformFlow().freeze(), MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL_FLOW)).freeze()):
        with pytest.raises(ValueError):
            flow.grid().velocity[0, 0, 0] = 1.0


def test_amplitudes_follow_the_step_length(seed):
    """Moves of changing length (a host's last step, a spin-up's) give the particles of amplitudes worked out every move."""
    dts = (0.5, 0.7, 0.5, 1.25)

    def fly(afresh):
        plume = LagrangianPlume(CFG, UniformFlow(), seed=seed)
        for k in range(24):
            if afresh:
                plume._amp_dt = None
            plume._advance(dts[k % len(dts)])
        return _state(plume)

    assert fly(False) == fly(True)


def _step_key_numba(key, step, salt=0):
    """The step key as it was worked out before: through the numba ``mix64`` on uint64."""
    return np.uint64(int(K.mix64(np.uint64((key + (step + 1) * K.GAMMA_STEP) & K.MASK64))) ^ salt)


def test_step_key_on_python_ints_is_the_numba_word(rng):
    keys = [0, 1, 2**63, 2**64 - 1, *rng.integers(0, 2**64, size=200, dtype=np.uint64).tolist()]
    for key in keys:
        for step in (0, 1, 17, 2**40, int(rng.integers(0, 2**31))):
            for salt in (0, K.RELEASE_SALT, SPIN_UP_SALT):
                got = K.step_key(key, step, salt)
                assert type(got) is np.uint64 and got == _step_key_numba(key, step, salt)
    for bad in (1.5, None, "1"):
        with pytest.raises(TypeError):
            K.step_key(bad, 0)
