"""Each numba kernel of the plume against its NumPy reference; the counter-based random stream; thread independence."""

import math

import numba
import numpy as np
import pytest

from plumesim.fields import _near_kernels as NK
from plumesim.fields import _plume_kernels as K
from plumesim.fields import _plume_reference as R
from plumesim.fields._flow_kernels import bilinear_at, cell_corners, is_planar
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume

BOX = np.array([-50.0, 550.0, -300.0, 300.0, -30.0, 0.0])
RISE = np.array([4.0 / 3.0 * 0.8, 2.0, 1.1, 6.0])  # (c43, z_v, a_v, height): a buoyant source


def _particles(rng, n):
    pos = np.column_stack([rng.uniform(-60, 560, n), rng.uniform(-310, 310, n), rng.uniform(-31, 1, n)])
    return pos, rng.uniform(0, 120, n)


def _grid(rng, planar):
    """The dynamic meandering current's grid (2-D: w is +0.0 everywhere, MODE_PLANAR applies), or that
    grid with a vertical current of a few cm/s added (MODE_GRID, w read)."""
    grid = MeanderingFlow(MeanderingFlowConfig.dynamic(warm_up_s=100.0), seed=3).grid()
    assert is_planar(grid.velocity)
    if planar:
        return grid
    velocity = grid.velocity.copy()
    velocity[:, :, 2] = rng.normal(0.0, 0.03, velocity.shape[:2])
    assert not is_planar(velocity)
    return grid._replace(velocity=velocity)


def _step(
    kernel,
    pos,
    age,
    n,
    dt,
    amp,
    *,
    mode=K.MODE_ROWS,
    uvel=np.zeros(3),
    grid=None,
    pvel=None,
    box=BOX,
    max_age=100.0,
    rise=np.zeros(4),
    reflect=False,
    key=None,
    inv_h=1.0,
    gather=None,
):
    """Run a step kernel; returns (removed list, near list) as the per-chunk lists concatenated."""
    nchunks = (n + K.CHUNK - 1) // K.CHUNK
    removed, counts = np.zeros(n, dtype=np.int64), np.zeros(nchunks, dtype=np.int64)
    near, near_counts = np.zeros(n, dtype=np.int64), np.zeros(nchunks, dtype=np.int64)
    if grid is None:
        velocity, gridp = np.zeros((1, 1, 12)), np.zeros(4)
    else:  # the kernels read the grid cell by cell; the one-by-one reference reads the grid itself
        gridp = np.array([grid.x0, grid.y0, 1 / grid.dx, 1 / grid.dy])
        velocity = grid.velocity if kernel is _one_by_one else cell_corners(grid.velocity, mode == K.MODE_PLANAR)
    kernel(
        pos,
        age,
        n,
        dt,
        amp,
        mode,
        uvel,
        velocity,
        gridp,
        np.zeros((0, 3)) if pvel is None else pvel,
        box,
        max_age,
        rise,
        reflect,
        K.step_key(1, 0) if key is None else key,
        inv_h,
        np.array([1.0, 0, 1, 0, 1, 0]) if gather is None else gather,
        removed,
        counts,
        near,
        near_counts,
    )
    return removed, counts, near, near_counts


def _listed(values, counts):
    return np.concatenate([values[c * K.CHUNK : c * K.CHUNK + counts[c]] for c in range(len(counts))]).astype(np.int64)


@pytest.mark.parametrize("mode", [K.MODE_GRID, K.MODE_PLANAR, K.MODE_ROWS, K.MODE_UNIFORM])
@pytest.mark.parametrize("reflect, rise", [(False, np.zeros(4)), (True, RISE)])
def test_step_kernel_matches_numpy_reference(rng, mode, reflect, rise):
    n = 3 * K.CHUNK + 123  # several chunks, the last one partial
    pos, age = _particles(rng, n)
    grid = _grid(rng, planar=mode != K.MODE_GRID)
    pvel = rng.normal(0.0, 0.3, (n, 3))
    uvel = np.array([0.37, -0.11, 0.02])
    amp = np.sqrt(6.0 * np.array([0.2, 0.3, 0.05]) * 0.7)
    key = K.step_key(12345, 17)
    inv_h = 1.0 / 1.5
    ref_pos, ref_age, alive = R.step_reference(
        pos,
        age,
        0.7,
        amp,
        grid if mode in (K.MODE_GRID, K.MODE_PLANAR) else None,
        pvel,
        BOX,
        100.0,
        rise,
        reflect,
        key,
        uniform=uvel if mode == K.MODE_UNIFORM else None,
    )
    k_pos, k_age = pos.copy(), age.copy()
    gather = np.array([40.0, 200.0, -100.0, 50.0, -12.0, -3.0])  # cells [40, 200) x [-100, 50) x [-12, -3)
    removed, counts, near, near_counts = _step(
        K.step_particles,
        k_pos,
        k_age,
        n,
        0.7,
        amp,
        mode=mode,
        uvel=uvel,
        grid=grid,
        pvel=pvel,
        rise=rise,
        reflect=reflect,
        key=key,
        inv_h=inv_h,
        gather=gather,
    )
    np.testing.assert_allclose(k_pos, ref_pos, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(k_age, ref_age)
    listed = _listed(removed, counts)
    np.testing.assert_array_equal(listed, np.flatnonzero(~alive))
    assert 0 < len(listed) < n
    # the gathered survivors: exactly those whose hash cell lies in the gather box
    cells = np.floor(k_pos * inv_h)
    inside = alive & np.all((cells >= gather[0::2]) & (cells < gather[1::2]), axis=1)
    np.testing.assert_array_equal(_listed(near, near_counts), np.flatnonzero(inside))
    assert 0 < inside.sum() < alive.sum()
    # compaction: the kernel and the vectorised reference leave the same arrays, and the moves say where rows went
    before = k_pos.copy()
    moves = np.zeros((len(listed), 2), dtype=np.int64)
    m = K.compact(k_pos, k_age, n, removed, counts, K.CHUNK, moves)
    c_pos, c_age = R.compact_reference(ref_pos, ref_age, alive)
    assert m == alive.sum() == len(c_age)
    np.testing.assert_allclose(k_pos[:m], c_pos, rtol=0, atol=1e-11)
    done = moves[moves[:, 0] >= 0]
    assert len(done) == np.sum(alive[m:]) and np.all(np.diff(done[:, 0]) < 0)
    np.testing.assert_array_equal(k_pos[done[:, 1]], before[done[:, 0]])
    # the near set after compaction (and with nothing released): the same particles, by their new indices
    idx = np.zeros(n, dtype=np.int64)
    k = NK.near_candidates(k_pos, m, m, near, near_counts, K.CHUNK, moves, inv_h, gather, idx)
    assert k == inside.sum() and np.all(np.diff(idx[:k]) > 0)
    np.testing.assert_array_equal(np.sort(before[inside], axis=0), np.sort(k_pos[idx[:k]], axis=0))


@numba.njit
def _one_by_one(
    pos,
    age,
    n,
    dt,
    amp,
    mode,
    uvel,
    velocity,
    grid,
    pvel,
    box,
    max_age,
    rise,
    reflect,
    key,
    inv_h,
    gather,
    removed,
    removed_count,
    near,
    near_count,
):
    """The step as it was written before the blocked kernel: one particle at a time, tested as it moves."""
    a0, a1, a2 = amp[0], amp[1], amp[2]
    g0, g1, g2, g3, g4, g5 = gather[0], gather[1], gather[2], gather[3], gather[4], gather[5]
    for c in range((n + K.CHUNK - 1) // K.CHUNK):
        lo, hi = c * K.CHUNK, min(n, (c + 1) * K.CHUNK)
        count = found = 0
        for i in range(lo, hi):
            u, v, w = uvel[0], uvel[1], uvel[2]
            if mode == K.MODE_GRID or mode == K.MODE_PLANAR:  # planar: the full grid's numbers, w read as well
                u, v, w = bilinear_at(velocity, grid[0], grid[1], grid[2], grid[3], pos[i, 0], pos[i, 1])
            elif mode == K.MODE_ROWS:
                u, v, w = pvel[i, 0], pvel[i, 1], pvel[i, 2]
            r0, r1, r2 = K._uniforms(key, i)
            a = age[i]
            x = pos[i, 0] + (u * dt + a0 * (2.0 * r0 - 1.0))
            y = pos[i, 1] + (v * dt + a1 * (2.0 * r1 - 1.0))
            z = pos[i, 2] + (w * dt + a2 * (2.0 * r2 - 1.0) + (K._rise(a + dt, rise) - K._rise(a, rise)))
            a += dt
            if reflect:
                if z > box[5]:
                    z = max(2.0 * box[5] - z, box[4])
                elif z < box[4]:
                    z = min(2.0 * box[4] - z, box[5])
            pos[i, 0], pos[i, 1], pos[i, 2], age[i] = x, y, z, a
            if x < box[0] or x > box[1] or y < box[2] or y > box[3] or z < box[4] or z > box[5] or a > max_age:
                removed[lo + count] = i
                count += 1
            elif g0 < g1 and K._in_gather(x, y, z, inv_h, g0, g1, g2, g3, g4, g5):
                near[lo + found] = i
                found += 1
        removed_count[c] = count
        near_count[c] = found


@pytest.mark.parametrize("mode", [K.MODE_GRID, K.MODE_PLANAR, K.MODE_ROWS, K.MODE_UNIFORM])
@pytest.mark.parametrize("reflect, rise", [(False, np.zeros(4)), (True, np.zeros(4)), (False, RISE), (True, RISE)])
@pytest.mark.parametrize("gathering", [True, False])
def test_blocked_step_kernel_is_bit_for_bit_the_particle_by_particle_step(rng, mode, reflect, rise, gathering):
    """The blocked kernel (moves a block, then scans only blocks with something to list) against the
    one-particle-at-a-time loop: the same positions and ages to the bit and the same lists, with
    blocks that hold nothing to list, blocks whose only listed particle is the first or the last,
    particles on the box's faces and on the gather cells' faces (to rounding), and a partial last block."""
    n = 2 * K.CHUNK + 5 * K.BLOCK + 77
    pos, age = _particles(rng, n)
    inside = (pos[:, 0] > 0) & (pos[:, 0] < 500) & (np.abs(pos[:, 1]) < 250) & (pos[:, 2] > -25) & (pos[:, 2] < -5)
    quiet = np.arange(n) // K.BLOCK % 3 == 1  # every third block: nothing to remove, far from the gather box
    pos[quiet] = np.column_stack(
        [rng.uniform(300, 500, quiet.sum()), rng.uniform(100, 250, quiet.sum()), rng.uniform(-25, -5, quiet.sum())]
    )
    age[quiet | inside] = np.minimum(age[quiet | inside], 90.0)
    first, last = 4 * K.BLOCK, 8 * K.BLOCK - 1  # in quiet blocks: the only particle to list there
    pos[first] = [400.0, 320.0, -10.0]
    age[last] = 99.99
    kdiff, dt = np.array([0.2, 0.3, 0.05]), 0.7
    amp = np.sqrt(6.0 * kdiff * dt)
    pvel = rng.normal(0.0, 0.3, (n, 3))
    uvel = np.array([0.37, -0.11, 0.02])
    grid = _grid(rng, planar=mode != K.MODE_GRID)
    inv_h = 1.0 / 1.5
    gather = np.array([40.0, 200.0, -100.0, 50.0, -12.0, -3.0]) if gathering else np.array([1.0, 0, 1, 0, 1, 0])
    key = K.step_key(777, 5)
    # particles that land on a face of the box (to rounding), all in quiet block 19, and just inside a face of the
    # gather cells, each alone in a quiet block (10, 13, 16): the blocks' test must not miss them
    probes = [((545.0, 0.0, -10.0), 0, BOX[1], 19), ((100.0, -295.0, -10.0), 1, BOX[2], 19),
              ((100.0, 0.0, -2.0), 2, BOX[5], 19), ((62.0, 0.0, -10.0), 0, 40.0 / inv_h + 1e-9, 10),
              ((100.0, 73.0, -10.0), 1, 50.0 / inv_h - 1e-9, 13), ((100.0, -140.0, -10.0), 1, -100.0 / inv_h + 1e-9, 16)]  # fmt: skip
    gathered = []
    for i, (start, axis, value, block) in enumerate(probes):
        j = block * K.BLOCK + 37 * i
        pos[j], age[j] = start, 10.0
        probe_p, probe_a = pos.copy(), age.copy()
        _step(
            _one_by_one,
            probe_p,
            probe_a,
            n,
            dt,
            amp,
            mode=mode,
            uvel=uvel,
            grid=grid,
            pvel=pvel,
            rise=rise,
            reflect=reflect,
            key=key,
            inv_h=inv_h,
            gather=gather,
        )
        pos[j, axis] += value - probe_p[j, axis]
        gathered += [j] if block != 19 else []
    outs = []
    for kernel in (_one_by_one, K.step_particles_serial, K.step_particles):
        p, a = pos.copy(), age.copy()
        lists = _step(
            kernel,
            p,
            a,
            n,
            dt,
            amp,
            mode=mode,
            uvel=uvel,
            grid=grid,
            pvel=pvel,
            rise=rise,
            reflect=reflect,
            key=key,
            inv_h=inv_h,
            gather=gather,
        )
        outs.append((p, a, _listed(*lists[:2]), _listed(*lists[2:])))
    ref = outs[0]
    assert 0 < len(ref[2]) < n and (0 < len(ref[3]) < n if gathering else len(ref[3]) == 0)
    assert first in ref[2] and last in ref[2]
    assert np.all(np.isin(gathered, ref[3])) == gathering
    for out in outs[1:]:
        np.testing.assert_array_equal(out[0].view(np.uint64), ref[0].view(np.uint64))
        np.testing.assert_array_equal(out[1].view(np.uint64), ref[1].view(np.uint64))
        np.testing.assert_array_equal(out[2], ref[2])
        np.testing.assert_array_equal(out[3], ref[3])


@pytest.mark.parametrize("pattern", ["random", "all", "none", "tail", "head"])
def test_compact_kernel_matches_reference_for_any_removal_pattern(rng, pattern):
    n = 50
    alive = {
        "random": rng.random(n) < 0.6,
        "all": np.zeros(n, bool),
        "none": np.ones(n, bool),
        "tail": np.arange(n) < 30,
        "head": np.arange(n) >= 20,
    }[pattern]
    pos, age = rng.normal(size=(n, 3)), np.arange(n, dtype=float)
    holes = np.flatnonzero(~alive).astype(np.int64)
    k_pos, k_age = pos.copy(), age.copy()
    moves = np.zeros((len(holes), 2), dtype=np.int64)
    m = K.compact(k_pos, k_age, n, holes, np.array([len(holes)], dtype=np.int64), 0, moves)
    r_pos, r_age = R.compact_reference(pos, age, alive)
    assert m == alive.sum()
    np.testing.assert_array_equal(k_age[:m], r_age)
    np.testing.assert_array_equal(k_pos[:m], r_pos)
    assert sorted(k_age[:m]) == sorted(age[alive])  # the survivors, each once
    done = moves[moves[:, 0] >= 0]  # each move: a survivor from at or above m into a hole below it
    assert len(done) == np.sum(alive[m:]) and np.all(moves[len(done) :] == -1)
    assert np.all(done[:, 0] >= m) and np.all(done[:, 1] < m) and np.all(np.diff(done[:, 0]) < 0)
    np.testing.assert_array_equal(k_age[done[:, 1]], age[done[:, 0]])


def test_release_kernel_matches_reference_and_fills_the_source_sphere():
    n_new, radius = 4000, 0.5
    source = np.array([50.0, 0.0, -10.0])
    vel, kdiff = np.array([0.5, 0.1, 0.0]), np.array([0.2, 0.2, 0.01])
    key = K.step_key(99, 3, K.RELEASE_SALT)
    pos, age = np.zeros((n_new, 3)), np.zeros(n_new)
    assert K.release(pos, age, 0, n_new, source, radius, 0.1, vel, kdiff, np.zeros(4), key) == n_new
    r_pos, r_age = R.release_reference(n_new, source, radius, 0.1, vel, kdiff, np.zeros(4), key)
    np.testing.assert_allclose(pos, r_pos, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(age, r_age)
    # uniform in the ball: mean radius**3 is R**3 / 2, release instants uniform over the step
    still = np.zeros((n_new, 3))
    K.release(still, age, 0, n_new, source, radius, 0.1, np.zeros(3), np.zeros(3), np.zeros(4), key)
    r3 = np.sum((still - source) ** 2, axis=1) ** 1.5
    assert r3.max() <= radius**3 + 1e-12
    assert r3.mean() == pytest.approx(radius**3 / 2, rel=0.05)
    assert age.mean() == pytest.approx(0.05, rel=0.05) and age.min() >= 0 and age.max() <= 0.1


def test_counter_based_uniforms_are_uniform_and_independent():
    u = R._uniforms(K.step_key(7, 0), np.arange(200_000))
    assert u.min() > 0 and u.max() < 1
    np.testing.assert_allclose(u.mean(axis=1), 0.5, atol=0.003)
    np.testing.assert_allclose(u.var(axis=1), 1 / 12, rtol=0.01)
    corr = np.corrcoef(u)
    assert np.abs(corr[np.triu_indices(3, 1)]).max() < 0.01
    other_step = R._uniforms(K.step_key(7, 1), np.arange(200_000))
    assert abs(np.corrcoef(u[0], other_step[0])[0, 1]) < 0.01
    # deciles of all the words: flat
    hist = np.histogram(u.ravel(), bins=10, range=(0, 1))[0] / u.size
    np.testing.assert_allclose(hist, 0.1, atol=0.002)


@pytest.mark.parametrize("mode", [K.MODE_ROWS, K.MODE_UNIFORM, K.MODE_GRID])
def test_turbulent_increment_has_variance_2_k_dt_per_axis(mode):
    """One step of 1e5 particles from one point: displacement mean U dt and variance 2 K dt per axis.

    The increment is uniform, so the sample variance's relative standard error is
    sqrt(0.8 / n) = 0.28 %; the tolerance (1 %) is 3.5 of them, and a step with the variance of
    a uniform on [-amp/2, amp/2] or [-2 amp, 2 amp] (a factor 4 off) or of another dt fails.
    The mean's tolerance is 4.5 standard errors.
    """
    n, dt = 100_000, 0.5
    kdiff = np.array([0.3, 0.1, 0.02])
    current = np.array([0.5, -0.2, 0.01])
    start = np.array([100.0, 0.0, -15.0])
    pos = np.tile(start, (n, 1))
    grid = UniformFlow(tuple(current)).grid()
    _step(
        K.step_particles,
        pos,
        np.zeros(n),
        n,
        dt,
        np.sqrt(6 * kdiff * dt),
        mode=mode,
        uvel=current,
        grid=grid,
        pvel=np.tile(current, (n, 1)),
        max_age=1e9,
    )
    disp = pos - start
    sd = np.sqrt(2 * kdiff * dt)
    assert np.all(np.abs(disp.mean(axis=0) - current * dt) < 4.5 * sd / np.sqrt(n))
    np.testing.assert_allclose(disp.var(axis=0), 2 * kdiff * dt, rtol=0.01)
    # each axis uniform on [-sqrt(6 K dt), sqrt(6 K dt)] about the advected point, independent of the others
    np.testing.assert_allclose(np.abs(disp - current * dt).max(axis=0), np.sqrt(6 * kdiff * dt), rtol=1e-4)
    assert np.abs(np.corrcoef(disp.T)[np.triu_indices(3, 1)]).max() < 0.015


def test_hash_query_matches_brute_force(rng):
    n = 20_000
    pos = np.column_stack([rng.normal(20, 3, n), rng.normal(0, 2, n), rng.normal(-10, 1.5, n)])
    cfg = PlumeConfig(query_radius_m=0.8, max_particles=n)
    plume = LagrangianPlume(cfg, UniformFlow((0.5, 0.0, 0.0)), seed=0)
    plume.set_particles(pos)
    points = np.column_stack([rng.normal(20, 3, 60), rng.normal(0, 2, 60), rng.normal(-10, 1.5, 60)])
    points = np.vstack([points, [[20.0, 0.0, -10.0], [1e5, 0.0, -10.0], [-60.0, -310.0, -40.0]]])  # dense, far, outside
    for radius in (0.3, 0.8, 2.5):  # smaller than, equal to and bigger than the hash cell
        expected = R.count_in_spheres_reference(points, radius, pos)
        np.testing.assert_array_equal(plume.count_within(points, radius), expected)
        assert expected.max() > 10
    volume = 4 / 3 * math.pi * 0.8**3
    np.testing.assert_allclose(
        plume.concentration(points),
        expected_conc := R.count_in_spheres_reference(points, 0.8, pos) * cfg.particle_mass_g / volume,
    )
    assert expected_conc.max() > 0


@pytest.mark.parametrize("sigma, cutoffs", [(0.25, 3.0), (0.5, 3.0), (1.0, 2.0), (0.8, 4.5)])
def test_gaussian_puff_kernel_matches_brute_force(rng, sigma, cutoffs):
    n = 20_000
    pos = np.column_stack([rng.normal(20, 3, n), rng.normal(0, 2, n), rng.normal(-10, 1.5, n)])
    cfg = PlumeConfig(sensing_kernel="gaussian", puff_sigma_m=sigma, puff_cutoff_sigmas=cutoffs, max_particles=n)
    plume = LagrangianPlume(cfg, UniformFlow((0.5, 0.0, 0.0)), seed=0)
    plume.set_particles(pos)
    points = np.column_stack([rng.normal(20, 3, 60), rng.normal(0, 2, 60), rng.normal(-10, 1.5, 60)])
    points = np.vstack([points, [[20.0, 0.0, -10.0], [1e5, 0.0, -10.0], [-60.0, -310.0, -40.0]]])  # dense, far, outside
    weights = R.gaussian_puffs_reference(points, sigma, sigma * cutoffs, pos)
    out = np.zeros(len(points))
    plume._ensure_hash()
    np.testing.assert_array_equal(plume._cell[:n], R.cell_hash_reference(pos, plume._inv_h))  # the hash's cells
    K.gaussian_puffs_at(
        points,
        sigma,
        sigma * cutoffs,
        plume._pos,
        plume._cell,
        plume._mask,
        plume._starts,
        plume._order,
        plume._inv_h,
        plume._cell_box,
        out,
    )
    np.testing.assert_allclose(out, weights, rtol=1e-12, atol=1e-300)
    assert weights.max() > 5.0 and weights[-2:].max() == 0.0
    expected = weights * cfg.particle_mass_g / ((2 * math.pi) ** 1.5 * sigma**3 * _inside(cutoffs))
    np.testing.assert_allclose(plume.sample(points), expected, rtol=1e-12)
    np.testing.assert_allclose(plume.puff_concentration(points), expected, rtol=1e-12)


def _inside(c):
    """Mass fraction of a 3-D standard Gaussian within radius c (chi distribution with 3 degrees of freedom)."""
    return math.erf(c / math.sqrt(2)) - math.sqrt(2 / math.pi) * c * math.exp(-c * c / 2)


def test_a_puff_carries_the_particles_mass_and_has_the_gaussian_shape():
    cfg = PlumeConfig(sensing_kernel="gaussian", puff_sigma_m=0.4, release_rate=20.0)
    plume = LagrangianPlume(cfg, UniformFlow(), seed=0)
    plume.set_particles([[100.0, 0.0, -10.0]])
    h = 0.04
    g = np.arange(-1.2, 1.2 + h / 2, h)
    x, y, z = np.meshgrid(100.0 + g, g, -10.0 + g, indexing="ij")
    c = plume.sample(np.column_stack([x.ravel(), y.ravel(), z.ravel()]))
    assert c.sum() * h**3 == pytest.approx(cfg.particle_mass_g, rel=2e-3)  # renormalised for the 3-sigma cut
    peak = cfg.particle_mass_g / ((2 * math.pi) ** 1.5 * 0.4**3 * _inside(3.0))
    assert plume.sample([[100.0, 0.0, -10.0]])[0] == pytest.approx(peak, rel=1e-12)
    assert plume.sample([[100.0, 0.4, -10.0]])[0] == pytest.approx(peak * math.exp(-0.5), rel=1e-12)
    assert plume.sample([[100.0, 0.0, -10.0 + 1.21]])[0] == 0.0  # past 3 sigma
    assert plume.concentration([[100.0, 0.0, -10.0]])[0] == pytest.approx(0.05 / (4 / 3 * math.pi))  # the sphere is still there


def test_hash_never_counts_a_particle_twice_when_visited_cells_share_a_bucket():
    # 64 buckets and a sphere touching 5 x 5 x 5 = 125 cells: buckets are necessarily shared.
    pos = np.array([[0.3, 0.2, -5.1], [1.1, -0.4, -4.6], [-0.9, 0.7, -5.5]])
    plume = LagrangianPlume(PlumeConfig(query_radius_m=1.0), UniformFlow(), seed=0)
    plume.set_particles(pos)
    pts = np.array([[0.0, 0.0, -5.0]])
    assert plume.count_within(pts, 2.0)[0] == 3
    assert plume.count_within(pts, 1.0)[0] == R.count_in_spheres_reference(pts, 1.0, pos)[0]


def test_same_particles_on_one_and_two_threads(seed):
    flow_cfg = MeanderingFlowConfig.dynamic(warm_up_s=300.0)
    results = []
    previous = numba.get_num_threads()
    try:
        for threads in (1, 2):
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            cfg = PlumeConfig(release_rate=300.0, parallel_min_particles=0)  # always the parallel kernel
            plume = LagrangianPlume(cfg, MeanderingFlow(flow_cfg, seed=seed), seed=seed)
            plume.spin_up(120.0, dt=0.5)
            for _ in range(20):
                plume.step(0.1)
            results.append((plume.positions.copy(), plume.ages.copy(), plume.concentration([[60.0, 0.0, -10.0]])))
    finally:
        numba.set_num_threads(previous)
    assert len(results[0][0]) > 4 * K.CHUNK  # enough particles for several parallel chunks
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    np.testing.assert_array_equal(results[0][2], results[1][2])


def test_numba_and_numpy_backends_evolve_the_same_plume(seed):
    cfg = PlumeConfig(release_rate=100.0, vertical_boundary="reflect", buoyancy_flux_m4ps3=0.002, rise_height_m=4.0)
    plumes = [
        LagrangianPlume(cfg, MeanderingFlow(MeanderingFlowConfig.meander(warm_up_s=100.0), seed=seed), seed=seed, backend=b)
        for b in ("numba", "numpy")
    ]
    for _ in range(60):
        for p in plumes:
            p.step(1.0)
    a, b = plumes
    assert a.n_particles == b.n_particles > 5000
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.ages, b.ages)


def test_serial_and_parallel_step_drivers_agree_bit_for_bit(rng):
    n = 5 * K.CHUNK + 7
    pos, age = _particles(rng, n)
    pvel = rng.normal(0.0, 0.3, (n, 3))
    gather = np.array([0.0, 400.0, -200.0, 200.0, -20.0, -5.0])
    outs = []
    for kernel in (K.step_particles, K.step_particles_serial):
        p, a = pos.copy(), age.copy()
        lists = _step(
            kernel, p, a, n, 0.5, np.full(3, 0.4), pvel=pvel, rise=RISE, reflect=True, key=K.step_key(3, 4), gather=gather
        )
        outs.append((p, a, *lists))
    for x, y in zip(*outs):
        np.testing.assert_array_equal(x, y)


def test_step_kernel_refuses_arrays_shorter_than_the_count(rng):
    pos, age = _particles(rng, 10)
    with pytest.raises(ValueError, match="arrays shorter than the particle count"):
        K.step_particles_serial(
            pos,
            age,
            10,
            0.1,
            np.zeros(3),
            K.MODE_ROWS,
            np.zeros(3),
            np.zeros((2, 2, 3)),
            np.zeros(4),
            np.zeros((3, 3)),
            BOX,
            100.0,
            np.zeros(4),
            False,
            K.step_key(1, 1),
            1.0,
            np.zeros(6),
            np.zeros(10, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
            np.zeros(10, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
        )
    with pytest.raises(ValueError, match="arrays shorter than the particle count"):  # the near list too
        K.step_particles_serial(
            pos,
            age,
            10,
            0.1,
            np.zeros(3),
            K.MODE_UNIFORM,
            np.zeros(3),
            np.zeros((2, 2, 3)),
            np.zeros(4),
            np.zeros((0, 3)),
            BOX,
            100.0,
            np.zeros(4),
            False,
            K.step_key(1, 1),
            1.0,
            np.zeros(6),
            np.zeros(10, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
            np.zeros(9, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
        )


def _gather_box_numpy(q, margin, inv_h, cell_box, max_cells):
    """The gather box as NearSet.gather_box computed it in NumPy before the kernel: (cells, gather) or None."""
    if not q[0] <= q[1]:
        return None
    lo, hi = cell_box[0::2], cell_box[1::2]
    cells = np.empty(6, dtype=np.int64)
    cells[0::2] = np.clip(np.floor((q[0::2] - margin) * inv_h), lo, hi + 1)
    cells[1::2] = np.clip(np.floor((q[1::2] + margin) * inv_h), lo - 1, hi)
    spans = cells[1::2] - cells[0::2]
    if np.any(spans < 0) or np.any(spans >= max_cells):
        return None
    gather = cells.astype(float)
    gather[1::2] += 1.0
    return cells, gather


def test_gather_box_kernel_matches_the_numpy_box(rng):
    """near_gather_box against the NumPy box: query boxes inside the domain, straddling and beyond its
    edges (up to 1e300 m), too long along one axis, and none (empty); it writes nothing when it gathers nothing."""
    inv_h = 1.0 / 1.5
    cell_box = np.floor(BOX.reshape(3, 2) * inv_h).astype(np.int64).ravel()
    gathered = refused = 0
    for k in range(3000):
        centre = rng.uniform(BOX[0::2] - 40, BOX[1::2] + 40)
        half = rng.uniform(0, 40, 3) if k % 3 else rng.uniform(0, 3, 3)
        q = np.empty(6)
        q[0::2], q[1::2] = centre - half, centre + half
        if k % 97 == 0:
            q[2 * (k % 3)] = -1e300
        if k % 101 == 0:
            q[:] = [np.inf, -np.inf] * 3
        margin = float(rng.choice([0.0, 0.4, 2.0]))
        cells, gather = np.full(6, -7, dtype=np.int64), np.full(6, -7.0)
        got = NK.near_gather_box(q, margin, inv_h, cell_box, 48, cells, gather)
        want = _gather_box_numpy(q, margin, inv_h, cell_box, 48)
        assert got == (want is not None)
        if want is None:
            refused += 1
            assert np.all(cells == -7) and np.all(gather == -7.0)
        else:
            gathered += 1
            np.testing.assert_array_equal(cells, want[0])
            np.testing.assert_array_equal(gather, want[1])
    assert gathered > 500 and refused > 500
