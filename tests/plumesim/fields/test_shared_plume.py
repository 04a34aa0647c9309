"""One plume flown by several missions in lockstep (plumesim.fields.shared): each view reads, and
samples the current, exactly as it would in a plume of its own."""

import copy

import numpy as np
import pytest

from plumesim.fields._plume_near import NearSet
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume
from plumesim.fields.shared import PlumeView
from plumesim.mission import registry, scenarios
from tests.plumesim.fields.test_plume import _nose_path


def _plume(flow: str, seed: int) -> LagrangianPlume:
    cfg = PlumeConfig(
        release_rate=100.0,
        diffusivity=(0.02, 0.02, 0.01),
        sensing_kernel="gaussian",
        puff_sigma_m=0.5,
        update_interval_s=0.5,
    )
    current = UniformFlow() if flow == "uniform" else MeanderingFlow(MeanderingFlowConfig.dynamic(warm_up_s=300.0), seed=seed)
    plume = LagrangianPlume(cfg, current, seed=seed)
    plume.spin_up(600.0, dt=1.0)
    return plume


def _paths(k):
    """Three sensor pairs at control step k: the zigzag up the plume, the same 8 m across, and one 60 m off
    (each view gathers its own particles; the far one's are not the others')."""
    a = _nose_path(k)
    return a, a + [0.0, 8.0, 0.0], a + [-30.0, 60.0, 0.0]


@pytest.mark.parametrize("flow", ["uniform", "dynamic"])
def test_views_read_what_plumes_of_their_own_read_bit_for_bit(seed, flow):
    shared = _plume(flow, seed)
    own = [copy.deepcopy(shared) for _ in range(3)]
    views = [PlumeView(shared) for _ in range(3)]
    ends = (1200, 500, 900)  # the views stop one by one: the last ones make the moves alone
    for k in range(1200):
        for i, (view, plume) in enumerate(zip(views, own)):
            if k >= ends[i]:
                continue
            points = _paths(k)[i]
            # as a host steps (tasks/plume_tracing.py): the current at the vehicle, the fields' step, the sensors
            here = points[:1]
            np.testing.assert_array_equal(view.flow.sample(here), plume.flow.sample(here))
            view.step(0.1)
            plume.step(0.1)
            assert view.time == plume.time and view.step_count == plume.step_count
            np.testing.assert_array_equal(view.sample(points), plume.sample(points))
            np.testing.assert_array_equal(view.concentration(points, radius=0.7), plume.concentration(points, radius=0.7))
    np.testing.assert_array_equal(shared.positions, own[0].positions)
    assert shared.step_count == own[0].step_count == 600 + 240  # the spin-up, then 120 s of moves
    assert np.mean([p.hash_queries for p in own]) < 12  # what a plume of its own answers from the full hash
    # the views' near sets answered their queries too, movers and followers alike: the full hash of the
    # shared plume is not rebuilt for the views that did not make a move
    assert shared.hash_queries <= sum(p.hash_queries for p in own)
    assert shared.near_queries + shared.hash_queries == 2 * sum(ends)


def test_a_scan_gathers_what_the_step_kernel_gathers(seed):
    plume = _plume("uniform", seed)
    points = np.array([[150.0, 0.1, -10.0], [150.0, -0.1, -10.0]])  # in the plume
    plume.sample(points)  # a query: the next move gathers around it
    gather = plume._near.gather_box(0.5).copy()
    plume.step(0.5)
    scanned = NearSet(plume.config.max_particles, plume._inv_h, plume._cell_box)
    scanned.index_scan(plume._pos, plume.n_particles, gather)
    assert scanned.valid and plume._near.valid

    def gathered(near):
        return int(near.starts[int(near.mask) + 1])  # build_hash's last start: the count

    k = gathered(plume._near)
    assert k > 50 and gathered(scanned) == k
    np.testing.assert_array_equal(scanned.idx[:k], plume._near.idx[:k])
    np.testing.assert_array_equal(scanned.pos[:k], plume._near.pos[:k])


def test_views_out_of_step_are_refused(seed):
    shared = _plume("uniform", seed)
    a, b = PlumeView(shared), PlumeView(shared)
    for _ in range(10):  # two moves of a, none of b
        a.step(0.1)
    with pytest.raises(RuntimeError, match="step this view to the plume's move first"):
        b.sample(_nose_path(0))  # a move behind: its query would read the moved plume
    with pytest.raises(RuntimeError, match="lockstep"):
        for _ in range(5):
            b.step(0.1)
    d = PlumeView(_plume("uniform", seed))
    e = PlumeView(d.plume)
    e.step(0.05)  # e's moves fall 0.05 s after d's
    with pytest.raises(RuntimeError, match=r"t = .* lockstep"):
        for _ in range(10):
            d.step(0.1)
            e.step(0.1)
    with pytest.raises(RuntimeError, match="make a new view"):
        a.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match="dt"):
        a.step(0.0)


def test_lockstep_hands_out_views_only_before_the_plume_moves():
    short = scenarios.dataclasses.replace(registry.get_scenario("straight"), spin_up_s=100.0, allow_short_spin_up=True)
    with scenarios.reusing_plumes(lockstep=True):
        a, b = short.build_plume(3), short.build_plume(3)
        assert isinstance(a, PlumeView) and a.plume is b.plume
        assert a.flow is not b.flow and a.flow is not a.plume.flow  # a current of its own each
        for _ in range(5):
            a.step(0.1)
        with pytest.raises(RuntimeError, match="reset before any of them steps"):
            short.build_plume(3)
        assert isinstance(short.build_plume(4), PlumeView)  # another seed: another plume
    with scenarios.reusing_plumes():  # without lockstep: copies, as before
        assert isinstance(short.build_plume(3), LagrangianPlume)
