"""Scene decoration: the stable particle subsample, the colours, the trail, the centreline."""

import math

import numpy as np
import pytest

from plumesim.planner.types import PlannerLog
from plumesim.render.config import RenderConfig
from plumesim.render.scene import (
    MissionTrace,
    centreline_of,
    colour_lut,
    log_fraction,
    particle_keys,
    plume_particle_keys,
    stable_subsample,
)


def _plume_like(rng, n, time_s=1500.0):
    """Particles released at random instants (as the plume's release does), their ages at ``time_s``."""
    release = np.sort(rng.uniform(0.0, time_s, n))
    return time_s, time_s - release


def test_particle_keys_follow_the_particle_not_its_index(rng):
    t, ages = _plume_like(rng, 5000)
    keys = particle_keys(t, ages)
    assert len(np.unique(keys)) == len(keys)
    # 250 steps of 0.5 s later every age has grown by the same 125 s: the keys are the same ones.
    later_ages = ages.copy()
    later_t = t
    for _ in range(250):
        later_ages += 0.5
        later_t += 0.5
    assert np.array_equal(particle_keys(later_t, later_ages), keys)
    # The plume's compaction reorders particles: the keys move with them.
    perm = rng.permutation(len(ages))
    assert np.array_equal(particle_keys(t, ages[perm]), keys[perm])


def test_a_real_plumes_keys_hold_between_its_moves_and_while_frozen():
    # regression: keys built from plume.time drifted on every 0.1 s step between the plume's
    # 0.5 s moves (and on every step of a frozen plume), so the video re-drew its subsample
    from plumesim.fields.config import PlumeConfig
    from plumesim.fields.flow import UniformFlow
    from plumesim.fields.plume import LagrangianPlume

    plume = LagrangianPlume(PlumeConfig(release_rate=20.0, update_interval_s=0.5), UniformFlow((0.5, 0.0, 0.0)), seed=0)
    plume.spin_up(60.0)
    keys = lambda: plume_particle_keys(plume)  # noqa: E731
    before = keys()
    for _ in range(4):  # 0.4 s: the plume has not moved
        plume.step(0.1)
        assert np.array_equal(keys(), before)
    plume.step(0.1)  # it moves: the survivors keep their keys, ten new particles join
    assert set(before.tolist()) <= set(keys().tolist()) and len(keys()) == len(before) + 10
    plume.freeze()
    frozen = keys()
    for _ in range(7):
        plume.step(0.1)
    assert np.array_equal(keys(), frozen)


def test_stable_subsample_is_the_smallest_keys_and_nested(rng):
    t, ages = _plume_like(rng, 20000)
    keys = particle_keys(t, ages)
    idx = stable_subsample(keys, 1000)
    assert len(idx) == 1000 and np.all(np.diff(idx) > 0)
    assert keys[idx].max() < np.sort(keys)[1000]  # exactly the 1000 smallest keys
    bigger = stable_subsample(keys, 3000)
    assert set(idx) <= set(bigger)  # a larger budget adds particles and keeps these
    # A uniform hash: the subsample keeps the plume's distribution (here: of release times).
    assert abs(np.median(ages[idx]) - np.median(ages)) < 0.08 * np.median(ages)
    # Candidates restrict the choice; fewer candidates than the budget: all of them.
    mask = ages < 100.0
    local = stable_subsample(keys, 50, mask)
    assert len(local) == 50 and np.all(mask[local])
    assert np.array_equal(stable_subsample(keys, 10**6, mask), np.flatnonzero(mask))
    assert len(stable_subsample(keys, 0)) == 0


def test_subsample_is_stable_when_particles_come_and_go(rng):
    t, ages = _plume_like(rng, 20000)
    keys = particle_keys(t, ages)
    chosen = set(keys[stable_subsample(keys, 2000)])
    # 2 % of the particles leave (the oldest), 2 % are released: most of the drawn ones stay drawn.
    keep = ages < np.quantile(ages, 0.98)
    t2, new_ages = t + 10.0, np.r_[ages[keep] + 10.0, rng.uniform(0, 10.0, 400)]
    keys2 = particle_keys(t2, new_ages)
    chosen2 = set(keys2[stable_subsample(keys2, 2000)])
    assert len(chosen & chosen2) > 0.95 * 2000


def test_log_fraction_and_colours():
    v = np.array([0.0, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0])
    f = log_fraction(v, 1e-4, 1.0)
    assert f == pytest.approx([0, 0, 0, 0.25, 0.5, 0.75, 1.0, 1.0])
    lut = colour_lut()
    assert lut.shape == (256, 4) and lut.dtype == np.float32 and np.all(lut[:, 3] == 1.0)
    assert lut[0, :3].sum() > 0.4  # the dark bottom of the colormap is cut off: visible in dark water


def test_trace_keeps_bounded_trail_with_behaviour_changes():
    cfg = RenderConfig(trail_spacing_m=1.0, trail_max_points=100, detection_spacing_m=2.0, max_detections=20)
    trace = MissionTrace(cfg)
    for i in range(2000):  # 0.2 m steps along x: 400 m
        behaviour = "find_plume" if i < 500 else ("track_in" if i < 1500 else "track_out")
        trace.record((0.2 * i, 0.0, -10.0), 0.0, behaviour, detected=600 <= i < 1400)
    pts, labels = trace.trail_xyz, trace.trail_behaviours
    assert len(pts) <= 100 and len(labels) == len(pts)
    assert pts[0, 0] == 0.0 and pts[-1, 0] == pytest.approx(0.2 * 1999, abs=8.0)  # the whole path stays drawn
    assert np.all(np.diff(pts[:, 0]) > 0)
    # The colours change where the behaviours did (to within the decimated spacing).
    change = [pts[i, 0] for i in range(1, len(labels)) if labels[i] != labels[i - 1]]
    assert change == pytest.approx([100.0, 300.0], abs=8.0)
    det = trace.detections_xyz
    assert len(det) <= 20 and det[:, 0].min() >= 120.0 - 1e-9 and det[:, 0].max() < 280.0
    assert trace.behaviour == "track_out" and trace.position[0] == pytest.approx(399.8)


def test_centreline_passes_through_the_fitted_points():
    log = PlannerLog()
    assert centreline_of(log) is None
    for i, (x, y) in enumerate([(400, 10), (400, -10), (380, 8), (380, -12), (360, 5)]):
        log.lt_point(10.0 * i, (x, y), "boundary")
    # The fit of the 4 most recent points at t = 40 s (CL_dir 178 deg); a later point is not part of it.
    log.cl_estimate(40.0, math.radians(178.0), math.tan(math.radians(-2.0)), 4, "ok", "switch")
    log.lt_point(50.0, (340, 0), "switch")
    (x0, y0), cl_dir = centreline_of(log)
    assert (x0, y0) == pytest.approx((380.0, -2.25))  # the centroid of the points of t = 10-40 s
    assert math.degrees(cl_dir) == pytest.approx(178.0)


@pytest.mark.parametrize("colour_by", ["concentration", "age"])
def test_prepare_particles_colours_the_stable_subsample(colour_by):
    from plumesim.fields.config import PlumeConfig
    from plumesim.fields.flow import UniformFlow
    from plumesim.fields.plume import LagrangianPlume
    from plumesim.render.scene import SceneDecorator, plume_particle_keys

    plume = LagrangianPlume(PlumeConfig(release_rate=50.0), UniformFlow((0.5, 0.0, 0.0)), seed=1)
    plume.spin_up(200.0)
    config = RenderConfig(particle_colour_by=colour_by, max_particles_overview=300)
    scene = SceneDecorator(config, source_xyz=(50.0, 0.0, -10.0), success_radius_m=5.0, sensing_radius_m=None, depth_m=10.0)
    scene.prepare_particles(plume, (100.0, 0.0, -10.0), ["overview"])
    pts, frac, rgba = scene._particles["global"]
    idx = stable_subsample(plume_particle_keys(plume), 300)
    np.testing.assert_array_equal(pts, plume.positions[idx])
    if colour_by == "age":
        lo, hi = config.age_range_s
        np.testing.assert_allclose(frac, np.clip((plume.ages[idx] - lo) / (hi - lo), 0.0, 1.0))
    else:
        np.testing.assert_allclose(frac, log_fraction(plume.sample(pts), *config.colour_range_gpm3))
    assert rgba.shape == (300, 4) and np.all(rgba[:, 3] == config.particle_alpha)
