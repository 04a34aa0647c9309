"""The Lagrangian plume: physics against the analytical solution, release and removal, cap, freezing, seeds, errors."""

import math
import warnings

import numpy as np
import pytest

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume, PlumeCapacityWarning, developed_plume
from plumesim.fields.protocol import FieldSet
from plumesim.validation import ConfigError

SMALL_FLOW = dict(x_range_m=(-100.0, 300.0), y_range_m=(-150.0, 150.0), warm_up_s=200.0)


class SampleOnlyFlow:
    """A user-defined current without the grid fast path: only the field protocol."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = 0

    def reset(self, rng):
        self.inner.reset(rng)

    def step(self, t, dt):
        self.inner.step(t=t, dt=dt)

    def sample(self, points):
        self.calls += 1
        return self.inner.sample(points)


def _analytic_plume_run(seed, release_rate, snapshots, distances):
    """Time-averaged statistics of a plume from a small source in a uniform current U = 1 m/s."""
    u, kdiff, q, source_radius = 1.0, (0.1, 0.1, 0.05), 2.0, 0.1
    cfg = PlumeConfig(
        source=(0.0, 0.0, -25.0),
        source_diameter=2 * source_radius,
        release_rate=release_rate,
        source_strength_gps=q,
        diffusivity=kdiff,
        domain=((-5.0, 40.0), (-20.0, 20.0), (-45.0, -5.0)),
        max_particles=200_000,
        max_age=100.0,
        query_radius_m=0.3,
    )
    plume = LagrangianPlume(cfg, UniformFlow((u, 0.0, 0.0)), seed=seed)
    plume.spin_up(40.0, dt=0.2)  # the plume reaches past the farthest distance
    ys = {x: [] for x in distances}
    zs = {x: [] for x in distances}
    conc = {x: [] for x in distances}
    for _ in range(snapshots):
        plume.spin_up(1.0, dt=0.2)  # 1 s apart: each particle is in a 1 m slab about once
        pos = plume.positions
        for x in distances:
            slab = np.abs(pos[:, 0] - x) < 0.5
            ys[x].append(pos[slab, 1])
            zs[x].append(pos[slab, 2] + 25.0)
            conc[x].append(plume.concentration([[x + dx, 0.0, -25.0] for dx in np.linspace(-1.0, 1.0, 5)]))
    out = {}
    for x in distances:
        # continuous point source: sigma^2 = 2 K x / U, plus the source sphere's R^2 / 5 per axis
        sigma_y = math.sqrt(2 * kdiff[1] * x / u + source_radius**2 / 5)
        sigma_z = math.sqrt(2 * kdiff[2] * x / u + source_radius**2 / 5)
        out[x] = dict(
            sigma_y=np.concatenate(ys[x]).std() / sigma_y,
            sigma_z=np.concatenate(zs[x]).std() / sigma_z,
            centreline=np.mean(conc[x]) / (q / (2 * math.pi * u * sigma_y * sigma_z)),
        )
    return out


def test_time_averaged_plume_matches_the_continuous_point_source_solution(seed):
    stats = _analytic_plume_run(seed, release_rate=2000.0, snapshots=20, distances=(10.0, 30.0))
    for x, s in stats.items():
        assert s["sigma_y"] == pytest.approx(1.0, abs=0.05), x
        assert s["sigma_z"] == pytest.approx(1.0, abs=0.05), x
        assert s["centreline"] == pytest.approx(1.0, abs=0.15), x


def test_time_averaged_plume_matches_the_analytical_solution_closely_with_more_particles(seed):
    stats = _analytic_plume_run(seed, release_rate=4000.0, snapshots=60, distances=(5.0, 15.0, 30.0))
    for x, s in stats.items():
        assert s["sigma_y"] == pytest.approx(1.0, abs=0.03), x
        assert s["centreline"] == pytest.approx(1.0, abs=0.05), x


def test_release_count_is_exact_and_particles_start_in_the_source_sphere(seed):
    cfg = PlumeConfig(release_rate=37.0, diffusivity=(0.0, 0.0, 0.0))
    plume = LagrangianPlume(cfg, UniformFlow((0.0, 0.0, 0.0)), seed=seed)
    for _ in range(100):
        plume.step(0.1)
    assert plume.n_particles == 370  # 37 /s over 10 s, fractions carried between steps
    assert plume.time == pytest.approx(10.0)
    d = np.linalg.norm(plume.positions - cfg.source, axis=1)
    assert d.max() <= 0.5 + 1e-12
    assert plume.ages.max() <= 10.0 + 1e-9


def test_particles_leave_through_the_domain_and_by_age(seed):
    cfg = PlumeConfig(release_rate=50.0, max_age=300.0, diffusivity=(0.0, 0.2, 0.01))
    plume = LagrangianPlume(cfg, UniformFlow((1.0, 0.0, 0.0)), seed=seed)
    plume.spin_up(700.0, dt=2.0)
    pos = plume.positions
    box = np.asarray(cfg.domain)
    assert np.all((pos >= box[:, 0]) & (pos <= box[:, 1]))
    assert plume.ages.max() <= 300.0
    assert pos[:, 0].max() == pytest.approx(50.0 + 300.0, abs=0.5)  # the oldest have travelled U * max_age
    assert plume.n_particles == pytest.approx(50.0 * 300.0, rel=0.01)


def test_surface_absorbs_or_reflects(seed):
    kwargs = dict(source=(0.0, 0.0, -1.0), diffusivity=(0.05, 0.05, 0.05), release_rate=100.0, max_age=1e4)
    absorbing = LagrangianPlume(PlumeConfig(**kwargs), UniformFlow((0.0, 0.0, 0.0)), seed=seed)
    reflecting = LagrangianPlume(PlumeConfig(**kwargs, vertical_boundary="reflect"), UniformFlow((0.0, 0.0, 0.0)), seed=seed)
    for plume in (absorbing, reflecting):
        plume.spin_up(100.0, dt=0.5)
    assert reflecting.n_particles == 10_000  # nothing lost through the surface
    assert reflecting.positions[:, 2].max() <= 0.0
    assert absorbing.n_particles < 9_000  # a source 1 m below the surface loses particles through it


def test_particle_cap_warns_counts_and_keeps_the_source_releasing(seed):
    cfg = PlumeConfig(release_rate=100.0, max_particles=1000)
    plume = LagrangianPlume(cfg, UniformFlow((0.5, 0.0, 0.0)), seed=seed)
    with pytest.warns(PlumeCapacityWarning, match="max_particles = 1000"):
        plume.spin_up(20.0, dt=0.5)
    assert plume.n_particles == 1000
    assert plume.dropped_particles == 1000
    assert plume.capacity_events == 20
    # the youngest are kept: the source never stops
    assert plume.ages.max() <= 10.0 + 1e-9
    assert plume.ages.min() < 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # one warning per realisation, not one per step
        plume.step(0.5)


def test_the_capacity_warning_points_at_the_caller_of_step(seed):
    plume = LagrangianPlume(PlumeConfig(release_rate=100.0, max_particles=50), UniformFlow((0.5, 0.0, 0.0)), seed=seed)
    with pytest.warns(PlumeCapacityWarning) as caught:
        plume.step(1.0)
    assert caught[0].filename == __file__  # not a line inside plumesim/plume.py


def test_same_seed_same_particles_and_other_seed_other_particles(seed):
    def run(s):
        p = LagrangianPlume(PlumeConfig(), MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL_FLOW), seed=1), seed=s)
        p.spin_up(60.0, dt=0.5)
        return p.positions.copy()

    a, b, c = run(seed), run(seed), run(seed + 1)
    np.testing.assert_array_equal(a, b)
    assert a.shape == c.shape and not np.array_equal(a, c)


def test_reset_restarts_the_particles_but_never_the_flow(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL_FLOW), seed=seed)
    plume = LagrangianPlume(PlumeConfig(), flow, seed=seed)
    plume.spin_up(30.0, dt=1.0)
    assert flow.time == pytest.approx(30.0)  # the plume advanced its flow
    grid = flow.grid().velocity.copy()
    plume.reset(np.random.default_rng(seed))
    assert plume.n_particles == 0 and plume.time == 0.0
    np.testing.assert_array_equal(flow.grid().velocity, grid)
    assert flow.time == pytest.approx(30.0)


def test_fieldset_leaves_the_flow_to_the_plume_and_steps_it_once(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL_FLOW), seed=seed)
    plume = LagrangianPlume(PlumeConfig(), flow, seed=seed)
    fields = FieldSet(flow, plume)
    assert fields.plume_advances_flow
    for k in range(30):
        fields.step(t=0.1 * k, dt=0.1)  # the protocol form step(t=..., dt=...)
    assert flow.time == pytest.approx(3.0)
    assert plume.time == pytest.approx(3.0)
    assert fields.concentration([[50.0, 0.0, -10.0]])[0] > 0


def test_frozen_plume_keeps_its_particles_and_its_flow(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL_FLOW), seed=seed)
    plume = LagrangianPlume(PlumeConfig(), flow, seed=seed)
    plume.spin_up(100.0, dt=1.0)
    plume.freeze()
    pos = plume.positions.copy()
    grid = flow.grid().velocity.copy()
    points = [[60.0, 0.0, -10.0], [90.0, 2.0, -10.0]]
    before = plume.concentration(points)
    for _ in range(50):
        plume.step(0.1)
    assert plume.frozen and plume.time == pytest.approx(105.0)
    np.testing.assert_array_equal(plume.positions, pos)
    np.testing.assert_array_equal(flow.grid().velocity, grid)
    np.testing.assert_array_equal(plume.concentration(points), before)
    plume.unfreeze()
    plume.step(0.1)
    assert not np.array_equal(plume.positions[: len(pos)], pos)


def test_spin_up_with_a_coarse_step_develops_the_same_plume(seed):
    stats = []
    for dt in (0.1, 5.0):
        plume = LagrangianPlume(PlumeConfig(release_rate=100.0), UniformFlow((0.5, 0.0, 0.0)), seed=seed)
        plume.spin_up(300.0, dt=dt)
        pos = plume.positions
        stats.append((plume.time, plume.n_particles, pos[:, 0].mean(), pos[:, 1].std(), pos[:, 2].std()))
    fine, coarse = stats
    assert fine[0] == pytest.approx(300.0) and coarse[0] == pytest.approx(300.0)
    assert fine[1] == coarse[1] == 30_000
    np.testing.assert_allclose(coarse[2:], fine[2:], rtol=0.02)


def test_update_interval_holds_the_particles_and_keeps_the_clock(seed):
    cfg = PlumeConfig(release_rate=100.0, update_interval_s=0.5)
    plume = LagrangianPlume(cfg, UniformFlow((0.5, 0.0, 0.0)), seed=seed)
    for _ in range(4):
        plume.step(0.1)
    assert plume.n_particles == 0 and plume.time == pytest.approx(0.4)
    plume.step(0.1)
    assert plume.n_particles == 50 and plume.step_count == 1


def test_a_flow_without_the_grid_fast_path_gives_the_same_plume(seed):
    inner = MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL_FLOW), seed=seed)
    slow = SampleOnlyFlow(MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL_FLOW), seed=seed))
    fast = LagrangianPlume(PlumeConfig(), inner, seed=seed)
    plain = LagrangianPlume(PlumeConfig(), slow, seed=seed)
    for _ in range(40):
        fast.step(0.5)
        plain.step(0.5)
    assert slow.calls == 40  # one vectorised call per step, not one per particle
    np.testing.assert_allclose(plain.positions, fast.positions, rtol=0, atol=1e-9)


def test_buoyant_particles_rise_by_the_morton_taylor_turner_law(seed):
    f0, alpha, d, height = 0.05, 0.1, 1.0, 8.0
    cfg = PlumeConfig(
        source=(50.0, 0.0, -28.0),
        source_diameter=d,
        diffusivity=(0.0, 0.0, 0.0),
        release_rate=20.0,
        buoyancy_flux_m4ps3=f0,
        entrainment_coefficient=alpha,
        rise_height_m=height,
    )
    plume = LagrangianPlume(cfg, UniformFlow((0.0, 0.0, 0.0)), seed=seed)
    plume.spin_up(60.0, dt=0.2)
    c = (25 * f0 / (48 * math.pi * alpha**2)) ** (1 / 3)  # w = c z^(-1/3), z from the virtual origin
    z_v = 5 * d / (12 * alpha)
    # released in a sphere of radius d/2: the rise is measured from each particle's start, so use the mean
    risen = plume.positions[:, 2] - cfg.source[2]
    ages = plume.ages
    for a in (2.0, 10.0):  # rises of about 1 m and 5 m, below the neutral level
        near = np.abs(ages - a) < 0.3
        z_from_origin = z_v + np.mean(risen[near])
        # the age at which an MTT particle reaches this height, from z^(4/3) = (4/3) c t
        t_mtt = 0.75 * (z_from_origin ** (4 / 3) - z_v ** (4 / 3)) / c
        assert t_mtt == pytest.approx(a, rel=0.05)
    assert np.max(risen) <= height + d / 2 + 1e-9
    assert np.mean(risen[ages > 50.0]) == pytest.approx(height, abs=0.05)  # stopped at the neutral level
    # the rise velocity at height z is c z^(-1/3)
    z_mid = z_v + 3.0
    a_mid = 0.75 * (z_mid ** (4 / 3) - z_v ** (4 / 3)) / c
    band = np.abs(ages - a_mid) < 1.0
    slope = np.polyfit(ages[band], risen[band], 1)[0]
    assert slope == pytest.approx(c * z_mid ** (-1 / 3), rel=0.05)


def test_concentration_is_tracer_mass_in_the_sensing_sphere_over_its_volume():
    cfg = PlumeConfig(release_rate=10.0, source_strength_gps=2.0, query_radius_m=0.5)
    plume = LagrangianPlume(cfg, UniformFlow(), seed=0)
    plume.set_particles([[100.0, 0.0, -10.0], [100.3, 0.0, -10.0], [100.0, 0.6, -10.0]])
    volume = 4 / 3 * math.pi * 0.5**3
    conc = plume.concentration([[100.0, 0.0, -10.0], [100.0, 0.6, -10.0], [200.0, 0.0, -10.0]])
    np.testing.assert_allclose(conc, [2 * 0.2 / volume, 1 * 0.2 / volume, 0.0])
    np.testing.assert_array_equal(plume.sample([[100.0, 0.0, -10.0]]), conc[:1])
    assert plume.concentration([[100.0, 0.0, -10.0]], radius=1.0)[0] == pytest.approx(3 * 0.2 / (4 / 3 * math.pi))
    with pytest.raises(ValueError, match="points must be finite"):
        plume.concentration([[np.nan, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"radius = -1\.0: must be finite and > 0"):
        plume.concentration([[0.0, 0.0, 0.0]], radius=-1.0)


def _full_hash_reading(plume, points, radius=None):
    """What the plume's spatial hash of every particle says at ``points`` (the path that does not use the near set)."""
    from plumesim.fields import _plume_kernels as K
    from plumesim.fields.plume import puff_normaliser

    cfg = plume.config
    pts = np.ascontiguousarray(points, dtype=float)
    n = plume.n_particles  # a hash of its own, built from the particles as they are now (the plume's state untouched)
    pos, cell, order = plume.positions.copy(), np.zeros(n, dtype=np.uint64), np.zeros(n, dtype=np.int64)
    mask = np.uint64((1 << max(n - 1, 63).bit_length()) - 1)
    starts = np.zeros(int(mask) + 2, dtype=np.int64)
    K.build_hash(pos, cell, n, plume._inv_h, mask, starts, order)
    args = (pos, cell, mask, starts, order, plume._inv_h, plume._cell_box)
    if radius is None and cfg.sensing_kernel == "gaussian":
        out = np.zeros(len(pts))
        K.gaussian_puffs_at(pts, cfg.puff_sigma_m, cfg.puff_cutoff_m, *args, out)
        return out * (cfg.particle_mass_g / puff_normaliser(cfg.puff_sigma_m, cfg.puff_cutoff_sigmas))
    radius = cfg.query_radius_m if radius is None else radius
    out = np.zeros(len(pts), dtype=np.int64)
    K.count_in_spheres(pts, radius, *args, out)
    return out * (cfg.particle_mass_g / (4.0 / 3.0 * math.pi * radius**3))


def _nose_path(k):
    """A sensor pair's positions at control step k: a vehicle at 2 m/s over ground zigzagging across the plume
    (60 deg legs, 40 m wide) while it moves up it, 0.2 m between the sensors."""
    leg = (k // 200) % 2
    heading = math.radians(120.0 if leg == 0 else -120.0)
    x = 300.0 - 0.1 * k
    y = -20.0 + (0.2 * (k % 200) if leg == 0 else 40.0 - 0.2 * (k % 200)) * math.sin(math.radians(60.0))
    c, s = math.cos(heading), math.sin(heading)
    nose = np.array([x, y, -10.0])
    side = 0.1 * np.array([-s, c, 0.0])
    return np.stack([nose + side, nose - side])


@pytest.mark.parametrize(
    "kernel, flow, threads",
    [("gaussian", "uniform", 1), ("sphere", "uniform", 1), ("gaussian", "meander", 1), ("gaussian", "uniform", 0)],
)
def test_sensor_readings_near_the_nose_equal_the_full_hash_bit_for_bit(seed, kernel, flow, threads):
    """The readings from the particles each move gathers near the sensors are the full hash's, exactly
    (the same particles summed in the same order), along a mission-like path, and nearly every one of
    them comes from the near set: the full hash is not rebuilt after every move."""
    cfg = PlumeConfig(
        release_rate=100.0,
        diffusivity=(0.02, 0.02, 0.01),
        sensing_kernel=kernel,
        puff_sigma_m=0.5,
        query_radius_m=1.0,
        update_interval_s=0.5,
        parallel_min_particles=10**9 if threads else 0,
    )
    current = UniformFlow() if flow == "uniform" else MeanderingFlow(MeanderingFlowConfig.meander(warm_up_s=300.0), seed=seed)
    plume = LagrangianPlume(cfg, current, seed=seed)
    plume.spin_up(600.0, dt=1.0)
    near, full = [], []
    for k in range(1200):  # 120 s at 10 Hz: 240 moves
        points = _nose_path(k)
        if k == 700:
            points = points + [0.0, 60.0, 0.0]  # a jump out of the gathered box: answered by the full hash, still exact
        near.append(plume.sample(points))
        full.append(_full_hash_reading(plume, points))
        plume.step(0.1)
    near, full = np.array(near), np.array(full)
    np.testing.assert_array_equal(near, full)
    assert np.mean(near > 0) > 0.2  # the path crosses the plume: the readings are not trivially zero
    # the full hash answers the samples before the first move, the jump and, when the union of the queries
    # since a move grows too big to gather (a 1 m hash: 60 m is over NEAR_MAX_CELLS), those until the next move
    assert plume.near_queries + plume.hash_queries == 1200 and plume.hash_queries <= 11


@pytest.mark.parametrize("max_particles", [20_000, 9_000])
def test_near_set_follows_compaction_release_and_capacity_drops(seed, max_particles):
    """Moves that remove particles by age (the compaction moves survivors into the holes), release them right
    at the sensors, or (a cap below the 12000 the plume would hold) drop the oldest at every release: the
    readings stay the full hash's, exactly."""
    cfg = PlumeConfig(
        source=(50.0, 0.0, -10.0),
        release_rate=400.0,
        diffusivity=(0.05, 0.05, 0.02),
        max_age=30.0,
        max_particles=max_particles,
        sensing_kernel="gaussian",
        puff_sigma_m=0.5,
        update_interval_s=0.5,
    )
    plume = LagrangianPlume(cfg, UniformFlow((0.3, 0.0, 0.0)), seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlumeCapacityWarning)
        plume.spin_up(35.0, dt=0.5)
        for k in range(300):
            x = 51.0 + 0.02 * k  # at the source: the sensors see the particles just released
            points = np.array([[x, 0.1, -10.0], [x, -0.1, -10.0]])
            np.testing.assert_array_equal(plume.sample(points), _full_hash_reading(plume, points))
            np.testing.assert_array_equal(plume.concentration(points, radius=0.7), _full_hash_reading(plume, points, 0.7))
            plume.step(0.1)
    assert plume.sample(points).min() > 0
    if max_particles > 12_000:
        assert plume.dropped_particles == 0 and 11_000 < plume.n_particles < 12_500  # removal by age balances the release
        assert plume.near_queries > 590
    else:  # a capacity drop reorders the particles: that move gathers nothing and the full hash answers
        assert plume.dropped_particles > 0 and plume.near_queries == 0


@pytest.mark.parametrize("threads", [1, 0])
def test_near_set_reads_only_the_chunks_of_this_move(seed, threads):
    """A plume held at two chunks' worth of particles (release 400/s, max_age 2 CHUNK / 400 s) crosses the
    chunk boundary again and again; the counts a larger plume's move left in its top chunk are not this
    move's (dynamic missions failed with "a survivor above the count that compact did not move")."""
    from plumesim.fields import _plume_kernels as K

    cfg = PlumeConfig(
        source=(50.0, 0.0, -10.0),
        release_rate=400.0,
        diffusivity=(0.05, 0.05, 0.02),
        max_age=2 * K.CHUNK / 400.0,
        sensing_kernel="gaussian",
        puff_sigma_m=0.5,
        update_interval_s=0.5,
        parallel_min_particles=10**9 if threads else 0,
    )
    plume = LagrangianPlume(cfg, UniformFlow((0.3, 0.0, 0.0)), seed=seed)
    plume.spin_up(10.0, dt=0.5)
    chunks = set()
    for k in range(600):
        x = 51.0 + 0.005 * k  # at the source: the newest particles, the top chunk's, are the ones gathered
        points = np.array([[x, 0.1, -10.0], [x, -0.1, -10.0]])
        np.testing.assert_array_equal(plume.sample(points), _full_hash_reading(plume, points))
        plume.step(0.1)
        chunks.add((plume.n_particles - 1) // K.CHUNK)
    assert chunks == {1, 2} and plume.near_queries > 590


def test_queries_far_outside_the_domain_gather_nothing_and_stay_exact(seed):
    """Small queries anywhere (1e300 m away, or straddling the domain's edge) only steer the next move's
    gather box, clipped to the domain's cells: the move neither fails nor gathers, and the readings are exact."""
    cfg = PlumeConfig(release_rate=200.0, update_interval_s=0.5)
    plume = LagrangianPlume(cfg, UniformFlow(), seed=seed)
    plume.spin_up(60.0, dt=1.0)
    for far in ([[1e300, 0.0, -10.0]], [[-1e300, -1e300, -1e300]], [[60.0, 0.0, 1e5]]):
        assert plume.sample(far)[0] == 0.0
        plume.step(0.5)
        assert not plume._near.valid  # nothing to gather: the box lies outside the domain's cells
    edge = np.array([[549.9, 0.0, -10.0], [60.0, 0.0, -0.2]])  # a box from the source to the far end: too big
    plume.sample(edge)
    plume.step(0.5)
    assert not plume._near.valid
    points = np.array([[60.0, 0.1, -10.0], [60.0, -0.1, -10.0]])
    plume.sample(points)
    plume.step(0.5)
    assert plume._near.valid
    np.testing.assert_array_equal(plume.sample(points), _full_hash_reading(plume, points))
    assert plume.sample(points).min() > 0


def test_a_uniform_current_moves_the_particles_as_its_grid_did():
    """The straight scenarios' 0.5 m/s current, read as one velocity, moves every particle bit for bit as the
    bilinear 2 x 2 grid of UniformFlow did (the weights of a constant sum to it exactly here), so missions
    fly as before; another current still matches the grid to round-off."""
    from plumesim.fields import _plume_kernels as K
    from plumesim.fields._flow_kernels import cell_corners

    rng = np.random.default_rng(5)
    n = 20_000
    pos0 = np.column_stack([rng.uniform(45.0, 550.0, n), rng.normal(0.0, 20.0, n), rng.uniform(-30.0, 0.0, n)])
    box = np.array([-50.0, 550.0, -300.0, 300.0, -30.0, 0.0])
    nch = (n + K.CHUNK - 1) // K.CHUNK
    for velocity, exact in (((0.5, 0.0, 0.0), True), ((0.37, -0.13, 0.0), False)):
        grid = UniformFlow(velocity).grid()
        out = []
        for mode in (K.MODE_GRID, K.MODE_UNIFORM):
            pos = pos0.copy()
            K.step_particles_serial(
                pos,
                np.zeros(n),
                n,
                0.5,
                np.full(3, 0.3),
                mode,
                np.array(velocity),
                cell_corners(grid.velocity, False),
                np.array([grid.x0, grid.y0, 1 / grid.dx, 1 / grid.dy]),
                pos[:0],
                box,
                1e9,
                np.zeros(4),
                False,
                K.step_key(9, 2),
                1.0,
                np.array([1.0, 0, 1, 0, 1, 0]),
                np.zeros(n, dtype=np.int64),
                np.zeros(nch, dtype=np.int64),
                np.zeros(n, dtype=np.int64),
                np.zeros(nch, dtype=np.int64),
            )
            out.append(pos)
        if exact:
            np.testing.assert_array_equal(out[0], out[1])
        else:
            np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-12)


def _pair_statistics(plume, rng, y_m, samples=400):
    """Fractions of sensor-pair samples (0.2 m apart across y, at y_m > 0 off the centreline y = 0) where
    the sensor nearer the centreline reads more, where the other one does, and where they tie."""
    x = rng.uniform(280.0, 320.0, samples)
    inner = plume.sample(np.column_stack([x, np.full(samples, y_m - 0.1), np.full(samples, -10.0)]))
    outer = plume.sample(np.column_stack([x, np.full(samples, y_m + 0.1), np.full(samples, -10.0)]))
    return np.mean(inner > outer), np.mean(outer > inner), np.mean(inner == outer)


@pytest.mark.parametrize("y_m", [3.0, 6.0])
def test_the_gaussian_kernel_shows_the_pair_which_side_the_centreline_is_on(rng, y_m):
    """The paper's premise (section III, conclusion): nearer the centreline the mean concentration is
    higher, and the pair 0.2 m apart must see it. A top-hat sphere around each sensor holds nearly the
    same particles as the other's, so its readings tie or flip; summed Gaussian puffs have a gradient."""
    # A slab of a straight plume 250 m from the source (0.5 m/s, K_y = 0.02, K_z = 0.01 m^2/s, 100 particles/s):
    # sigma_y = 4.5 m, sigma_z = 3.2 m, 200 particles per metre along x.
    n = 60 * 200
    pos = np.column_stack([rng.uniform(270.0, 330.0, n), rng.normal(0.0, 4.5, n), rng.normal(-10.0, 3.2, n)])
    sphere = LagrangianPlume(PlumeConfig(release_rate=100.0), UniformFlow(), seed=0)
    gaussian = LagrangianPlume(
        PlumeConfig(release_rate=100.0, sensing_kernel="gaussian", puff_sigma_m=1.0), UniformFlow(), seed=0
    )
    for plume in (sphere, gaussian):
        plume.set_particles(pos)
    right, wrong, ties = _pair_statistics(gaussian, rng, y_m)
    assert right > 0.85 and wrong < 0.15 and ties == 0.0
    right_s, wrong_s, ties_s = _pair_statistics(sphere, rng, y_m)
    # a 1 m sphere: ties and flips, far from the 30 of 50 (60 %) the side test needs
    assert right_s < 0.5 and ties_s > 0.2


def test_scenario_plumes_reach_the_far_end_of_the_area_within_twenty_minutes():
    plume = developed_plume(seed=3, spin_up_s=1200.0, dt=2.0)
    assert plume.positions[:, 0].max() > 460.0 and not plume.frozen
    assert developed_plume(seed=3, spin_up_s=30.0, freeze=True).frozen


def test_bad_arguments_are_rejected():
    with pytest.raises(TypeError, match="must be a PlumeConfig"):
        LagrangianPlume(None, UniformFlow())
    with pytest.raises(TypeError, match="must implement the field protocol"):
        LagrangianPlume(PlumeConfig(), object())
    with pytest.raises(ConfigError, match=r"LagrangianPlume\.backend = 'cuda': must be one of 'numba', 'numpy'"):
        LagrangianPlume(PlumeConfig(), UniformFlow(), backend="cuda")
    plume = LagrangianPlume(PlumeConfig(max_particles=10), UniformFlow())
    with pytest.raises(ValueError, match=r"dt = 0\.0: must be finite and > 0"):
        plume.step(0.0)
    with pytest.raises(ValueError, match=r"duration = -1\.0: must be finite and >= 0"):
        plume.spin_up(-1.0)
    with pytest.raises(ValueError, match=r"11 particles: more than max_particles = 10"):
        plume.set_particles(np.zeros((11, 3)))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(source=(1.0, 2.0)), r"PlumeConfig\.source = \(1\.0, 2\.0\): must be 3 real numbers"),
        (dict(source_diameter=-1.0), r"PlumeConfig\.source_diameter = -1\.0: must be >= 0"),
        (dict(release_rate=-1.0), r"PlumeConfig\.release_rate = -1\.0: must be > 0"),
        (dict(release_rate=0.0), r"PlumeConfig\.release_rate = 0\.0: must be > 0"),
        (dict(source_strength_gps=0.0), r"PlumeConfig\.source_strength_gps = 0\.0: must be > 0"),
        (dict(diffusivity=(0.1, -0.1, 0.0)), r"PlumeConfig\.diffusivity = \(0\.1, -0\.1, 0\.0\): must be >= 0 in every"),
        (
            dict(domain=((0.0, 1.0), (0.0, 1.0))),
            r"PlumeConfig\.domain = .*: must be \(\(xmin, xmax\), \(ymin, ymax\), \(zmin, zmax\)\)",
        ),
        (dict(domain=((0.0, 1.0), (0.0, math.inf), (0.0, 1.0))), r"PlumeConfig\.domain = .*: must be finite"),
        (
            dict(domain=((-50.0, 550.0), (300.0, -300.0), (-30.0, 0.0))),
            r"PlumeConfig\.domain = .*: y interval must have low < high",
        ),
        (
            dict(domain=((-50.0, 550.0), (-300.0, 300.0), (-30.0, -30.0))),
            r"PlumeConfig\.domain = .*: z interval must have low < high",
        ),
        (dict(source=(600.0, 0.0, -10.0)), r"PlumeConfig\.source = \(600\.0, 0\.0, -10\.0\): must lie inside domain"),
        (dict(source=(50.0, 0.0, -0.2)), r"PlumeConfig\.source = \(50\.0, 0\.0, -0\.2\): must lie inside domain .* diameter 1 m"),
        (dict(max_particles=0), r"PlumeConfig\.max_particles = 0: must be an integer in \[1, 2147483647\]"),
        (dict(max_particles=1e5), r"PlumeConfig\.max_particles = 100000\.0: must be an integer"),
        (dict(max_age=0.0), r"PlumeConfig\.max_age = 0\.0: must be > 0"),
        (dict(query_radius_m=-0.5), r"PlumeConfig\.query_radius_m = -0\.5: must be > 0"),
        (dict(query_radius_m=1e-4), r"PlumeConfig\.query_radius_m = 0\.0001: must be > max\|domain\| / \(2\*\*20 - 1\)"),
        (dict(vertical_boundary="sticky"), r"PlumeConfig\.vertical_boundary = 'sticky': must be one of 'absorb', 'reflect'"),
        (dict(buoyancy_flux_m4ps3=-1.0), r"PlumeConfig\.buoyancy_flux_m4ps3 = -1\.0: must be >= 0"),
        (dict(entrainment_coefficient=0.0), r"PlumeConfig\.entrainment_coefficient = 0\.0: must be in \(0, 1\]"),
        (dict(rise_height_m=0.0), r"PlumeConfig\.rise_height_m = 0\.0: must be > 0"),
        (dict(buoyancy_flux_m4ps3=0.1, rise_height_m=15.0), r"PlumeConfig\.rise_height_m = 15\.0: must keep the rise below"),
        (dict(update_interval_s=-0.1), r"PlumeConfig\.update_interval_s = -0\.1: must be >= 0"),
        (dict(parallel_min_particles=-1), r"PlumeConfig\.parallel_min_particles = -1: must be an integer in \[0, inf\]"),
    ],
)
def test_plume_config_errors_name_field_value_and_range(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PlumeConfig(**kwargs)


def test_plume_config_defaults_are_the_papers_mission():
    cfg = PlumeConfig()
    assert cfg.source == (50.0, 0.0, -10.0) and cfg.source_diameter == 1.0
    assert cfg.particle_mass_g == pytest.approx(cfg.source_strength_gps / cfg.release_rate)
