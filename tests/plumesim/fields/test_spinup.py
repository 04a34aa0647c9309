"""The closed-form spin-up of a plume in a uniform steady current against the stepped one it replaces.

The stepped plumes below are what ``spin_up(..., method='stepped')`` (today's missions) builds;
the drawn ones must have the same statistics: particle counts, means and variances per age bin
(with strong removal at the surface and seabed, so the bridge-crossing correction is exercised),
and what the sensors read downstream.
"""

import dataclasses
import warnings

import numpy as np
import pytest

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume, PlumeCapacityWarning, developed_plume
from plumesim.mission.registry import SCENARIOS
from plumesim.validation import ConfigError

U = 0.5
SPIN_S = 1200.0
# K_z = 0.05: the walk reaches sigma_z = 10 m in 1000 s, with the surface 10 m above the source
# and the seabed 20 m below it: about a third of the oldest particles are removed on the way.
STRONG = PlumeConfig(release_rate=20.0, diffusivity=(0.05, 0.05, 0.05), sensing_kernel="gaussian", update_interval_s=0.5)
BINS = np.arange(0.0, 1001.0, 200.0)  # the plume leaves the domain (x = 550 m) past 1000 s


def _plume(cfg, method, seed, velocity=(U, 0.0, 0.0)):
    plume = LagrangianPlume(cfg, UniformFlow(velocity), seed=seed)
    plume.spin_up(SPIN_S, dt=1.0, method=method)
    return plume


def _moments(plume):
    """Per age bin: the count, the mean and the variance of the position less the advection, per axis."""
    ages = plume.ages
    resid = plume.positions - np.array(plume.config.source) - np.outer(ages, plume.flow.velocity)
    which = np.digitize(ages, BINS) - 1
    counts, means, variances = [], [], []
    for b in range(len(BINS) - 1):
        r = resid[which == b]
        counts.append(len(r))
        means.append(r.mean(axis=0))
        variances.append(r.var(axis=0))
    return np.array(counts), np.array(means), np.array(variances)


@pytest.fixture(scope="module")
def strong_moments():
    out = {}
    for method in ("closed_form", "stepped"):
        runs = [_moments(_plume(STRONG, method, seed)) for seed in range(3)]
        out[method] = tuple(np.mean([r[k] for r in runs], axis=0) for k in range(3))
    return out


def test_counts_per_age_bin_match_the_stepped_plume(strong_moments):
    drawn, stepped = strong_moments["closed_form"][0], strong_moments["stepped"][0]
    released = STRONG.release_rate * np.diff(BINS)
    # About a third of the oldest bin is removed on the way (endpoint-only removal keeps 83 %).
    assert stepped[-1] < 0.72 * released[-1]
    # 4 standard errors of the difference of two binomial means over 3 seeds each.
    tol = 4.0 * np.sqrt(2.0 * stepped * (1.0 - stepped / released) / 3.0)
    np.testing.assert_array_less(np.abs(drawn - stepped), tol + 1.0)


def test_means_and_variances_per_age_bin_match_the_stepped_plume(strong_moments):
    (_, m_d, v_d), (_, m_s, v_s) = strong_moments["closed_form"], strong_moments["stepped"]
    mid = 0.5 * (BINS[:-1] + BINS[1:])
    free = 2.0 * np.outer(mid, STRONG.diffusivity)  # the free walk's variance at the bin's mean age
    # No drift left once the advection is removed (z's mean moves a little: the surface removes the risers).
    np.testing.assert_array_less(np.abs(m_d - m_s)[:, :2], 4.0 * np.sqrt(free[:, :2] / 3000.0) + 0.05)
    np.testing.assert_array_less(np.abs(m_d - m_s)[:, 2], 0.35)
    # Variances within 8 % of the stepped plume's (a factor 2 in 2 K a fails by far), and the
    # horizontal ones near the free walk's.
    np.testing.assert_allclose(v_d, v_s, rtol=0.08)
    np.testing.assert_allclose(v_d[:, :2], free[:, :2], rtol=0.08)
    assert np.all(v_d[2:, 2] < 0.9 * free[2:, 2])  # the removal at the faces narrows the column


def test_sensor_statistics_match_the_stepped_plume():
    """Mean reading, detection rate and the pair's difference across the plume at x = 150-450 m (3 seeds each)."""
    scn = SCENARIOS["straight"]
    cfg, threshold = scn.plume, scn.chem_sensor.threshold_gpm3
    ys = np.arange(-15.0, 15.01, 0.5)
    xs = np.arange(150.0, 451.0, 25.0)
    left = np.array([(x, y + 0.1, -scn.depth_m) for x in xs for y in ys])
    right = left - [0.0, 0.2, 0.0]

    def stats(method):
        out = []
        for seed in range(3):
            plume = _plume(cfg, method, seed)
            c_l, c_r = plume.sample(left), plume.sample(right)
            out.append([c_l.mean(), (c_l > threshold).mean(), np.abs(c_l - c_r).mean(), plume.n_particles])
        return np.mean(out, axis=0)

    drawn, stepped = stats("closed_form"), stats("stepped")
    assert stepped[0] > 5 * threshold and 0.4 < stepped[1] < 0.9
    np.testing.assert_allclose(drawn[0], stepped[0], rtol=0.08)  # mean concentration
    assert abs(drawn[1] - stepped[1]) < 0.04  # detection rate
    np.testing.assert_allclose(drawn[2], stepped[2], rtol=0.10)  # the pair's difference
    np.testing.assert_allclose(drawn[3], stepped[3], rtol=0.005)  # live particles


def test_closed_form_is_deterministic_per_seed_and_keeps_the_clock():
    a, b, c = (_plume(STRONG, "closed_form", seed) for seed in (5, 5, 6))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.ages, b.ages)
    assert a.n_particles != c.n_particles or not np.array_equal(a.positions, c.positions)
    assert a.time == a.ages_time_s == SPIN_S and a.ages.max() <= SPIN_S
    # The mission steps on from it as from a stepped plume: the next release starts at the source.
    a.step(0.5)
    assert np.count_nonzero(a.ages <= 0.5) == STRONG.release_rate * 0.5 and np.count_nonzero(a.ages < 1.0) == 20


def test_reflecting_column_is_folded_not_removed():
    cfg = dataclasses.replace(STRONG, vertical_boundary="reflect")
    drawn, stepped = (_moments(_plume(cfg, m, 1)) for m in ("closed_form", "stepped"))
    assert np.all(drawn[0][:-1] == STRONG.release_rate * 200.0)  # nothing lost before the plume reaches x = 550 m
    np.testing.assert_allclose(drawn[2][:, 2], stepped[2][:, 2], rtol=0.12)


def test_auto_steps_where_there_is_no_closed_form_and_closed_form_refuses():
    small = dict(x_range_m=(-100.0, 300.0), y_range_m=(-150.0, 150.0), warm_up_s=100.0)
    cfg = dataclasses.replace(STRONG, domain=((-50.0, 250.0), (-100.0, 100.0), (-30.0, 0.0)))

    def meander():
        return LagrangianPlume(cfg, MeanderingFlow(MeanderingFlowConfig(**small), seed=0), seed=0)

    auto, stepped = meander(), meander()
    auto.spin_up(60.0, method="auto")
    stepped.spin_up(60.0, method="stepped")
    np.testing.assert_array_equal(auto.positions, stepped.positions)
    with pytest.raises(ValueError, match="closed_form.*UniformFlow"):
        meander().spin_up(60.0, method="closed_form")
    used = _plume(STRONG, "stepped", 0)
    with pytest.raises(ValueError, match="fresh plume"):
        used.spin_up(10.0, method="closed_form")
    buoyant_reflect = dataclasses.replace(STRONG, vertical_boundary="reflect", buoyancy_flux_m4ps3=0.01, rise_height_m=5.0)
    with pytest.raises(ValueError, match="vertical drift"):
        _plume(buoyant_reflect, "closed_form", 0)
    with pytest.raises(ConfigError, match="method"):
        _plume(STRONG, "drawn", 0)


def test_closed_form_over_capacity_steps_instead():
    cfg = dataclasses.replace(STRONG, max_particles=5000)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        drawn = _plume(cfg, "closed_form", 2)
        stepped = _plume(cfg, "stepped", 2)
    assert any(issubclass(w.category, PlumeCapacityWarning) for w in caught)
    np.testing.assert_array_equal(drawn.positions, stepped.positions)
    assert drawn.dropped_particles == stepped.dropped_particles > 0


def test_scenario_spin_up_method_is_validated_and_used():
    straight = SCENARIOS["straight"]
    assert straight.spin_up_method == "auto"
    with pytest.raises(ConfigError, match=r"Scenario.spin_up_method = 'closed_form': needs a uniform steady current"):
        dataclasses.replace(SCENARIOS["meander"], spin_up_method="closed_form")
    with pytest.raises(ConfigError, match=r"Scenario.spin_up_method = 'fast'.*'auto', 'closed_form', 'stepped'"):
        dataclasses.replace(straight, spin_up_method="fast")
    with pytest.raises(ConfigError, match="spin_up_step_s"):
        dataclasses.replace(straight, spin_up_step_s=0.0)
    short = dataclasses.replace(straight, spin_up_s=200.0, allow_short_spin_up=True)
    drawn = short.build_plume(3)
    stepped = dataclasses.replace(short, spin_up_method="stepped").build_plume(3)
    assert drawn.time == stepped.time == 200.0
    assert abs(drawn.n_particles - stepped.n_particles) <= 1
    assert not np.array_equal(np.sort(drawn.positions[:, 0]), np.sort(stepped.positions[:, 0]))
    with pytest.raises(ConfigError, match="spin_up_method"):
        developed_plume(seed=0, spin_up_s=10.0, spin_up_method="fast")


def test_removal_follows_how_often_the_stepped_plume_looks():
    """Coarse steps (20 s, sigma_z 2.8 m a step) miss excursions through the faces: the drawn plume
    matches the stepped one at its step (the barrier shifted by 0.5826 sigma sqrt(dt)), and keeps
    far fewer at 1 s."""
    cfg = dataclasses.replace(STRONG, diffusivity=(0.05, 0.05, 0.2))

    def counts(method, dt):
        runs = []
        for seed in range(4):
            plume = LagrangianPlume(cfg, UniformFlow((U, 0.0, 0.0)), seed=seed)
            plume.spin_up(SPIN_S, dt=dt, method=method)
            runs.append(np.histogram(plume.ages, BINS)[0])
        return np.mean(runs, axis=0)

    stepped, drawn, fine = counts("stepped", 20.0), counts("closed_form", 20.0), counts("closed_form", 1.0)
    np.testing.assert_allclose(drawn, stepped, rtol=0.07)
    assert np.all(fine[2:] < 0.88 * stepped[2:])
