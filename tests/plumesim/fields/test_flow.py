"""Current fields: uniform, meandering (Farrell et al. 2002), frozen; their kernels; their configuration errors."""

import math

import numpy as np
import pytest

from plumesim.fields import _flow_kernels as FK
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import ColouredNoise, FlowGrid, FrozenFlow, MeanderingFlow, UniformFlow, current_from_config
from plumesim.fields.plume import LagrangianPlume, developed_plume
from plumesim.fields.protocol import Field, FieldSet
from plumesim.validation import ConfigError

# A small grid keeps these tests quick; the physics does not depend on the grid's extent.
SMALL = dict(x_range_m=(-100.0, 300.0), y_range_m=(-150.0, 150.0), warm_up_s=200.0)


def test_uniform_flow_samples_its_velocity_everywhere_and_offers_the_grid_fast_path():
    flow = UniformFlow(velocity=(0.4, -0.1, 0.02))
    assert isinstance(flow, Field)
    pts = np.array([[0.0, 0.0, -10.0], [1e4, -3e3, -1.0], [-50.0, 7.0, -29.0]])
    np.testing.assert_array_equal(flow.sample(pts), np.tile([0.4, -0.1, 0.02], (3, 1)))
    np.testing.assert_allclose(flow.grid().sample(pts), flow.sample(pts), rtol=0, atol=1e-15)
    flow.step(t=0.0, dt=1.0)
    flow.reset(np.random.default_rng(0))
    np.testing.assert_array_equal(flow.freeze().sample(pts), flow.sample(pts))


def test_uniform_flow_rejects_a_bad_velocity():
    with pytest.raises(ConfigError, match=r"UniformFlow\.velocity = \(1, 2\): must be 3 real numbers"):
        UniformFlow(velocity=(1, 2))


def test_is_uniform_finds_a_grid_the_same_at_every_node(rng):
    """True for a uniform grid (of any size, -0.0 and 0.0 alike), False once any one node or
    component differs, wherever it is, or holds a NaN."""
    assert FK.is_uniform(UniformFlow((0.3, -0.1, 0.0)).grid().velocity)
    for nx, ny in ((2, 2), (5, 3), (71, 71)):
        v = np.ascontiguousarray(np.broadcast_to([0.3, 0.0, -0.0], (nx, ny, 3)))
        v[0, 0, 2] = 0.0
        assert FK.is_uniform(v)
        for i, j, c in ((0, 0, 0), (nx - 1, ny - 1, 2), (nx // 2, ny - 1, 1), (1, 0, 0)):
            w = v.copy()
            w[i, j, c] = np.nextafter(w[i, j, c], 1.0)
            assert not FK.is_uniform(w)
            w[i, j, c] = np.nan
            assert not FK.is_uniform(w)
    assert not FK.is_uniform(MeanderingFlow(MeanderingFlowConfig.meander(warm_up_s=10.0), seed=1).grid().velocity)


def test_is_planar_needs_a_w_of_plus_zero_at_every_node():
    """The meandering current is planar (w = +0.0 everywhere); one node's w of 1e-300, -0.0 or NaN is not."""
    v = MeanderingFlow(MeanderingFlowConfig.meander(warm_up_s=10.0), seed=1).grid().velocity
    assert FK.is_planar(v) and not FK.is_planar(UniformFlow((0.5, 0.0, 0.01)).grid().velocity)
    for value in (1e-300, -0.0, np.nan, np.inf, -np.inf):
        for node in ((0, 0), (v.shape[0] - 1, v.shape[1] - 1), (3, 5)):
            w = v.copy()
            w[node + (2,)] = value
            assert not FK.is_planar(w)


def test_numba_plume_in_a_gridded_current_with_a_vertical_part_is_the_numpy_plume(seed):
    """A frozen grid with a vertical current at some nodes is stepped with w read (MODE_GRID, not the
    planar mode); the same grid with w = 0 takes the planar mode: both as the NumPy backend's plume."""
    grid = MeanderingFlow(MeanderingFlowConfig.dynamic(warm_up_s=100.0), seed=seed).grid()
    velocity = grid.velocity.copy()
    velocity[10:30, 30:40, 2] = 0.02
    cfg = PlumeConfig(release_rate=100.0)
    mean_z = []
    for v in (velocity, grid.velocity):
        plumes = [LagrangianPlume(cfg, FrozenFlow(grid._replace(velocity=v)), seed=seed, backend=b) for b in ("numba", "numpy")]
        for _ in range(200):
            for p in plumes:
                p.step(1.0)
        a, b = plumes
        assert a.n_particles == b.n_particles > 10_000
        np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)
        mean_z.append(a.positions[:, 2].mean())
    assert mean_z[0] > mean_z[1] + 0.5  # the vertical current lifted the particles it reached


def test_bilinear_cols_are_bilinear_at_bit_for_bit(rng):
    """The columns read from the grid's cell corners (cell_corners) equal bilinear_at point by point,
    inside the grid, on its nodes and beyond its edges; a planar grid's w row is left as it was (the
    plume's scratch keeps bilinear_at's +0.0 there)."""
    import numba

    @numba.njit
    def pointwise(velocity, x0, y0, idx, idy, pts, out):
        for k in range(pts.shape[0]):
            out[k, 0], out[k, 1], out[k, 2] = FK.bilinear_at(velocity, x0, y0, idx, idy, pts[k, 0], pts[k, 1])

    @numba.njit
    def cols(flat, lo, hi, velocity, x0, y0, idx, idy, planar, out):
        FK.bilinear_cols(flat, lo, hi, FK.cell_corners(velocity, planar), x0, y0, idx, idy, planar, out)

    grid = MeanderingFlow(MeanderingFlowConfig.dynamic(warm_up_s=50.0), seed=2).grid()
    tilted = grid.velocity.copy()
    tilted[:, :, 2] = rng.normal(0.0, 0.02, tilted.shape[:2])
    n = 3000
    pts = np.column_stack([rng.uniform(-200, 700, n), rng.uniform(-450, 450, n), rng.uniform(-30, 0, n)])
    pts[:50, :2] = grid.x0 + 10.0 * rng.integers(0, 70, (50, 2))  # on nodes
    for velocity, planar in ((grid.velocity, True), (tilted, False)):
        want, got = np.zeros((n, 3)), np.full((3, n - 7), 7.5)
        pointwise(velocity, grid.x0, grid.y0, 1 / grid.dx, 1 / grid.dy, pts, want)
        cols(pts.reshape(-1), 7, n, velocity, grid.x0, grid.y0, 1 / grid.dx, 1 / grid.dy, planar, got)
        np.testing.assert_array_equal(got[:2].view(np.uint64), want[7:, :2].T.view(np.uint64))
        if planar:
            assert np.all(got[2] == 7.5) and np.all(want[:, 2] == 0.0)  # untouched; bilinear_at's w is +0.0
            assert not np.signbit(want[:, 2]).any()
        else:
            np.testing.assert_array_equal(got[2].view(np.uint64), want[7:, 2].view(np.uint64))
            assert np.any(want[:, 2] != 0.0)


def test_cell_corners_hold_each_cells_four_nodes_per_component(rng):
    """cell_corners(velocity, planar)[i, j] is u's, then v's (then w's) values at the nodes (i, j), (i + 1, j),
    (i, j + 1), (i + 1, j + 1): what bilinear_cols weighs by w00, w10, w01, w11."""
    velocity = rng.normal(size=(5, 4, 3))
    for planar, ncomp in ((True, 2), (False, 3)):
        corners = FK.cell_corners(velocity, planar)
        assert corners.shape == (4, 3, 4 * ncomp)
        for i in range(4):
            for j in range(3):
                want = [velocity[a, b, c] for c in range(ncomp) for a, b in ((i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1))]
                assert corners[i, j].tolist() == want


def test_sample_grid_kernel_matches_numpy_reference(rng):
    velocity = rng.normal(size=(7, 5, 3))
    pts = np.column_stack([rng.uniform(-30, 90, 500), rng.uniform(-40, 60, 500), rng.uniform(-30, 0, 500)])
    out = np.empty_like(pts)
    FK.sample_grid(velocity, -5.0, 3.0, 12.0, 9.0, pts, out)
    ref = FK.sample_grid_reference(velocity, -5.0, 3.0, 12.0, 9.0, pts)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-13)
    # at the nodes, bilinear interpolation returns the node values exactly; beyond the grid, the edge value
    node = np.array([[-5.0 + 12.0 * 2, 3.0 + 9.0 * 3, 0.0], [-1e3, 3.0 + 9.0 * 1, 0.0]])
    FK.sample_grid(velocity, -5.0, 3.0, 12.0, 9.0, node, out[:2])
    np.testing.assert_allclose(out[:2], [velocity[2, 3], velocity[0, 1]], atol=1e-14)


def test_advance_interior_kernel_matches_numpy_reference(rng):
    old = np.zeros((12, 9, 3))
    old[..., 0] = 0.5 + 0.1 * rng.normal(size=(12, 9))
    old[..., 1] = 0.1 * rng.normal(size=(12, 9))
    new = old.copy()
    FK.advance_interior(old, new, 7.0, 10.0, 8.0, 1.0, 0.5)
    ref = FK.advance_interior_reference(old, 7.0, 10.0, 8.0, 1.0, 0.5)
    np.testing.assert_allclose(new, ref, rtol=0, atol=1e-13)


def test_advection_diffusion_carries_a_bump_downstream_at_the_mean_speed():
    # A Gaussian bump of v (sigma 40 m) in u = 0.5 m/s: after 400 s its centre has moved 200 m
    # and, with K = 2 m^2/s (0.5 K in the equation), its variance grown by 2 * 0.5 K t = 800 m^2.
    dx, u, t_end, dt = 10.0, 0.5, 400.0, 5.0
    x = np.arange(0.0, 800.0 + dx, dx)
    y = np.arange(0.0, 200.0 + dx, dx)
    field = np.zeros((len(x), len(y), 3))
    field[..., 0] = u
    field[..., 1] = 0.05 * np.exp(-((x[:, None] - 200.0) ** 2) / (2 * 40.0**2))
    scratch = field.copy()
    for _ in range(int(t_end / dt)):
        FK.advance_interior(field, scratch, dt, dx, dx, 1.0, 1.0)
        field, scratch = scratch, field
    profile = field[:, len(y) // 2, 1]
    centre = np.sum(x * profile) / np.sum(profile)
    var = np.sum((x - centre) ** 2 * profile) / np.sum(profile)
    assert centre == pytest.approx(200.0 + u * t_end, abs=2.0)
    assert var == pytest.approx(40.0**2 + 2 * 1.0 * t_end, rel=0.1)


def test_coloured_noise_has_the_configured_variance_and_correlation_time(rng):
    noise = ColouredNoise(400, gain=1.4, damping=0.7, bandwidth_radps=0.01)
    noise.reset(rng)
    tau = noise.correlation_time_s  # 2 zeta / omega = 140 s
    dt = tau / 10
    series = np.empty((1500, noise.channels))
    for k in range(len(series)):
        noise.step(dt)
        series[k] = noise.output
    assert series.var() == pytest.approx(noise.std**2, rel=0.05)
    assert noise.std == pytest.approx(1.4 * math.sqrt(0.01 / 2.8))
    centred = series - series.mean(axis=0)
    lags = int(8 * tau / dt)
    acf = np.array([np.mean(centred[: len(series) - k] * centred[k:]) for k in range(lags)]) / centred.var()
    integral_scale = dt * (acf.sum() - 0.5 * acf[0])  # trapezoid from lag 0
    assert integral_scale == pytest.approx(tau, rel=0.2)
    # the shape too: the damped-oscillator autocorrelation at one and two time scales
    zeta, omega = 0.7, 0.01
    wd = omega * math.sqrt(1 - zeta**2)
    for lag in (10, 20):
        s = lag * dt
        rho = math.exp(-zeta * omega * s) * (math.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * s))
        assert acf[lag] == pytest.approx(rho, abs=0.05)


def test_coloured_noise_statistics_do_not_depend_on_the_step(rng):
    # the exact discretisation keeps the stationary variance for a step as long as the time scale
    for dt in (1.0, 140.0):
        noise = ColouredNoise(2000, gain=1.0, damping=0.5, bandwidth_radps=0.04)
        noise.reset(rng)
        for _ in range(50):
            noise.step(dt)
        assert noise.output.var() == pytest.approx(noise.std**2, rel=0.1)


def test_meandering_flow_corners_carry_the_configured_noise(seed):
    cfg = MeanderingFlowConfig.dynamic(**SMALL)
    flow = MeanderingFlow(cfg, seed=seed)
    samples = []
    for _ in range(3000):  # 3000 * 5 s = 600 correlation times of 25 s
        flow.step(t=flow.time, dt=cfg.timestep_s)
        samples.append(flow.corner_velocity() - cfg.mean_velocity_mps)
    samples = np.array(samples)
    assert samples.var() == pytest.approx(cfg.noise_std_mps**2, rel=0.2)
    assert abs(samples.mean()) < 0.2 * cfg.noise_std_mps


def test_meandering_flow_boundary_is_the_linear_blend_of_the_corners(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL), seed=seed)
    vel = flow.grid().velocity
    c = flow.corner_velocity()
    ramp = np.linspace(0, 1, vel.shape[0])[:, None]
    np.testing.assert_allclose(vel[:, 0, :2], c[0] + ramp * (c[1] - c[0]), atol=1e-14)
    np.testing.assert_allclose(vel[[0, -1, 0, -1], [0, 0, -1, -1], :2], c, atol=1e-14)
    assert np.all(vel[..., 2] == 0.0)


@pytest.mark.parametrize("shape", [(2, 2), (3, 7), (41, 31)])
def test_apply_boundary_kernel_is_the_numpy_blend_bit_for_bit(rng, shape):
    velocity = rng.normal(size=(*shape, 3))
    noise, mean = rng.normal(scale=0.3, size=8), rng.normal(size=2)
    ramp_x, ramp_y = np.linspace(0.0, 1.0, shape[0]), np.linspace(0.0, 1.0, shape[1])
    want = velocity.copy()
    FK.apply_boundary_reference(want, noise, tuple(mean), ramp_x, ramp_y)
    got = velocity.copy()
    FK.apply_boundary(got, noise, mean, ramp_x, ramp_y)
    assert got.tobytes() == want.tobytes()


def test_meandering_flow_steps_its_boundary_as_the_numpy_blend(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL), seed=seed)
    for k in range(4):
        flow.step(t=flow.time, dt=flow.config.timestep_s)
        want = flow.grid().velocity.copy()
        FK.apply_boundary_reference(want, flow.noise.output, flow.config.mean_velocity_mps, flow._ramp_x, flow._ramp_y)
        assert flow.grid().velocity.tobytes() == want.tobytes()


def test_meandering_flow_is_deterministic_for_a_seed_and_varies_in_space_and_time(seed):
    cfg = MeanderingFlowConfig.meander(**SMALL)
    a, b, other = MeanderingFlow(cfg, seed=seed), MeanderingFlow(cfg, seed=seed), MeanderingFlow(cfg, seed=seed + 1)
    np.testing.assert_array_equal(a.grid().velocity, b.grid().velocity)
    assert not np.array_equal(a.grid().velocity, other.grid().velocity)
    before = a.grid().velocity.copy()
    a.step(t=0.0, dt=300.0)
    assert np.abs(a.grid().velocity - before).max() > 0.01
    assert before[..., 1].std() > 0.005  # spatial structure, not a uniform field


def test_meandering_flow_holds_between_grid_steps_and_keeps_an_exact_clock(seed):
    cfg = MeanderingFlowConfig.meander(**SMALL)
    flow = MeanderingFlow(cfg, seed=seed)
    before = flow.grid().velocity.copy()
    for _ in range(49):  # 4.9 s < one 5 s grid step
        flow.step(t=flow.time, dt=0.1)
    np.testing.assert_array_equal(flow.grid().velocity, before)
    flow.step(t=flow.time, dt=0.1)
    assert not np.array_equal(flow.grid().velocity, before)
    assert flow.time == pytest.approx(5.0, abs=1e-12)
    pts = np.array([[37.0, -12.0, -10.0]])
    g = flow.grid()
    np.testing.assert_allclose(flow.sample(pts), FK.sample_grid_reference(g.velocity, g.x0, g.y0, g.dx, g.dy, pts), atol=1e-14)


def test_meandering_flow_rejects_a_negative_step(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL), seed=seed)
    with pytest.raises(ValueError, match=r"dt = -1\.0: must be finite and >= 0"):
        flow.step(t=0.0, dt=-1.0)
    with pytest.raises(ValueError, match="points must be finite"):
        flow.sample([[np.inf, 0.0, 0.0]])


def test_frozen_flow_is_a_snapshot_that_never_evolves(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.dynamic(**SMALL), seed=seed)
    frozen = flow.freeze()
    pts = np.array([[10.0, 5.0, -10.0], [250.0, -100.0, -10.0]])
    snapshot = flow.sample(pts)
    flow.step(t=0.0, dt=100.0)
    frozen.step(t=0.0, dt=100.0)
    frozen.reset(np.random.default_rng(1))
    np.testing.assert_array_equal(frozen.sample(pts), snapshot)
    assert not np.allclose(flow.sample(pts), snapshot)
    assert frozen.freeze() is frozen
    with pytest.raises(ValueError, match="expected \\(nx, ny, 3\\)"):
        FrozenFlow(FlowGrid(0.0, 0.0, 1.0, 1.0, np.zeros((1, 4, 3))))


def test_fieldset_steps_a_flow_without_a_plume(seed):
    flow = MeanderingFlow(MeanderingFlowConfig.meander(**SMALL), seed=seed)
    fields = FieldSet(flow)
    fields.step(t=0.0, dt=10.0)
    assert flow.time == pytest.approx(10.0)
    assert fields.current([0.0, 0.0, -10.0]).shape == (1, 3)


@pytest.mark.parametrize("name", ["meander", "dynamic"])
def test_a_plume_in_the_meandering_flow_meanders_more_with_distance(name):
    """Documented statistics (8 seeds, 1100 s spin-up, centreline = median y in 10 m slabs).

    Measured over 16 seeds: RMS lateral excursion of the centreline 5-6 m at x = 100 m,
    16-17 m at 200 m, 26-29 m at 300 m, 32-35 m at 400 m (straight plume: under 1 m), and no
    particle of the operational x range beyond |y| = 250 m. The test asks for an excursion
    that grows with distance, at least three times larger at 400 m than at 100 m, between 12
    and 80 m at 400 m, and 99.9 % of the particles inside the area's lateral bounds.
    """
    xs = (100.0, 250.0, 400.0)
    centre = []
    inside = []
    for seed in range(8):
        plume = developed_plume(flow_config=MeanderingFlowConfig.preset(name), seed=seed, spin_up_s=1100.0, dt=2.0)
        pos = plume.positions
        centre.append([_centreline(pos, x) for x in xs])
        area = (pos[:, 0] >= 0) & (pos[:, 0] <= 500)
        inside.append(np.mean(np.abs(pos[area, 1]) < 250.0))
    rms = np.sqrt(np.mean(np.square(centre), axis=0))
    assert rms[0] < rms[1] < rms[2]
    assert rms[2] > 3 * rms[0]
    assert 12.0 < rms[2] < 80.0
    assert min(inside) > 0.999


def test_the_dynamic_plume_moves_faster_than_the_meandering_one():
    """The centreline at x = 250 m shifts over 60 s by 8.6 m RMS (dynamic) against 4.0 m (meander), 6 seeds."""
    shift = {}
    for name in ("meander", "dynamic"):
        moves = []
        for seed in range(6):
            flow_seq, plume_seq = np.random.SeedSequence(seed).spawn(2)
            plume = LagrangianPlume(
                PlumeConfig(), current_from_config(MeanderingFlowConfig.preset(name), seed=flow_seq), seed=plume_seq
            )
            plume.spin_up(800.0, dt=2.0)
            before = _centreline(plume.positions, 250.0)
            plume.spin_up(60.0, dt=1.0)
            moves.append(_centreline(plume.positions, 250.0) - before)
        shift[name] = np.sqrt(np.mean(np.square(moves)))
    assert shift["dynamic"] > 1.5 * shift["meander"] > 3.0


def _centreline(pos, x):
    return np.median(pos[np.abs(pos[:, 0] - x) < 5.0, 1])


def test_no_config_is_uniform_flow_and_a_config_of_another_type_is_rejected():
    flow = current_from_config(None, speed_mps=0.7)
    assert isinstance(flow, UniformFlow) and flow.velocity[0] == 0.7
    meander = current_from_config(MeanderingFlowConfig.meander(), seed=1, speed_mps=0.7)
    assert isinstance(meander, MeanderingFlow) and meander.config.mean_velocity_mps == (0.5, 0.0)
    with pytest.raises(
        ConfigError, match=r"current_from_config.config = 'wavy': must be None \(uniform flow\) or a MeanderingFlowConfig"
    ):
        current_from_config("wavy")


def test_presets_give_the_documented_noise_levels():
    meander, dynamic = MeanderingFlowConfig.meander(), MeanderingFlowConfig.dynamic()
    assert meander.noise_correlation_time_s == pytest.approx(140.0)
    assert dynamic.noise_correlation_time_s == pytest.approx(25.0)
    assert dynamic.noise_std_mps > meander.noise_std_mps
    assert MeanderingFlowConfig.preset("dynamic", cell_size_m=5.0).cell_size_m == 5.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(mean_velocity_mps=(0.5,)), r"MeanderingFlowConfig\.mean_velocity_mps = \(0\.5,\): must be 2 real numbers"),
        (dict(noise_gain=-1.0), r"MeanderingFlowConfig\.noise_gain = -1\.0: must be >= 0"),
        (dict(noise_damping=0.0), r"MeanderingFlowConfig\.noise_damping = 0\.0: must be > 0"),
        (dict(noise_bandwidth_radps=-0.1), r"MeanderingFlowConfig\.noise_bandwidth_radps = -0\.1: must be > 0"),
        (dict(diffusivity_m2ps=(1.0, -1.0)), r"MeanderingFlowConfig\.diffusivity_m2ps = \(1\.0, -1\.0\): must be >= 0 in every"),
        (dict(x_range_m=(600.0, -100.0)), r"MeanderingFlowConfig\.x_range_m = \(600\.0, -100\.0\): must be \(low, high\)"),
        (dict(y_range_m=(0.0, 0.0)), r"MeanderingFlowConfig\.y_range_m = \(0\.0, 0\.0\): must be \(low, high\)"),
        (dict(cell_size_m=0.0), r"MeanderingFlowConfig\.cell_size_m = 0\.0: must be > 0"),
        (dict(cell_size_m=300.0), r"MeanderingFlowConfig\.cell_size_m = 300\.0: must give at least 4 grid nodes along x_range_m"),
        (dict(timestep_s=0.0), r"MeanderingFlowConfig\.timestep_s = 0\.0: must be > 0"),
        (dict(timestep_s=30.0), r"MeanderingFlowConfig\.timestep_s = 30\.0: must be <= cell_size_m\*\*2 / \(Kx \+ Ky\) = 25 s"),
        (dict(warm_up_s=-1.0), r"MeanderingFlowConfig\.warm_up_s = -1\.0: must be >= 0"),
    ],
)
def test_meandering_flow_config_errors_name_field_value_and_range(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        MeanderingFlowConfig(**kwargs)


def test_unknown_preset_is_rejected():
    with pytest.raises(ConfigError, match=r"MeanderingFlowConfig\.preset = 'calm': must be one of 'meander', 'dynamic'"):
        MeanderingFlowConfig.preset("calm")
