"""infotaxis's belief and scores against hand computations: Bayes' rule on a small grid of hypotheses (with and
without the hidden wander), the legs' information and space-aware value against a brute-force expectation over
every outcome sequence, and the legs' geometry."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from plumesim.geometry import ConvexArea, rectangle_corners
from plumesim.planner.infotaxis import _kernels as k
from plumesim.planner.infotaxis.belief import ParticleBelief, area_planes
from plumesim.planner.infotaxis.config import InfotaxisConfig
from plumesim.planner.infotaxis.model import model_array, wander_states
from plumesim.planner.infotaxis.moves import candidate_legs, choose_leg

AREA = ConvexArea(rectangle_corners((0.0, 500.0), (-250.0, 250.0)))


def _hand_p_hit(cfg, source, theta, g, points, volumes):
    """The model's P(hit) written out from its formulas (the documentation's infotaxis page)."""
    a = 0.5 * cfg.model_source_diameter_m
    s0 = a * a / 5.0 + cfg.model_puff_sigma_m**2
    u = cfg.model_current_mps / g
    kh, kz = cfg.model_diffusivity_m2ps
    lam = 0.0
    for (x, y), v in zip(points, volumes):
        dx, dy = x - source[0], y - source[1]
        d = dx * math.cos(theta) + dy * math.sin(theta)
        c = -dx * math.sin(theta) + dy * math.cos(theta)
        dp = max(d, 0.0)
        var = s0 + 2.0 * kh * dp / u + (cfg.model_spread * dp) ** 2
        varz = s0 + 2.0 * kz * dp / u
        tail = math.exp(-(d * d) / (2.0 * s0)) if d < 0.0 else 1.0
        density = cfg.model_release_rate_hz / (2.0 * math.pi * u * math.sqrt(var * varz))
        lam += v * density * math.exp(-(c * c) / (2.0 * var)) * tail
    return cfg.false_alarm + (1.0 - cfg.false_alarm - cfg.miss_floor) * (1.0 - math.exp(-lam))


def _grid_belief(cfg):
    belief = ParticleBelief(cfg, AREA)
    xs, ys = np.meshgrid([100.0, 104.0, 108.0, 112.0], [-3.0, -1.0, 1.0, 3.0])
    theta = np.tile([0.0, 0.05, -0.05, 0.1], 4)
    belief.set_particles(xs.ravel(), ys.ravel(), theta, g=np.tile([1.0, 1.5], 8))
    return belief


# Windows of two sub-points each, 1 m apart, sweeping 1.5 m^3 each: across the plume 14 m down-flow,
# just up-flow of the middle sources, and 30 m down-flow to the side.
WINDOWS = [
    ((120.0, 120.0), (-0.5, 0.5), True),
    ((106.0, 106.0), (0.0, 1.0), False),
    ((140.0, 141.0), (4.0, 4.0), True),
]


@pytest.mark.parametrize("power", [1.0, 0.5])
def test_the_update_is_bayes_rule_on_a_small_grid(power):
    cfg = InfotaxisConfig(n_particles=16, wander_states=1, resample_ess=1e-9, explore_fraction=0.0, likelihood_power=power)
    belief = _grid_belief(cfg)
    expected = np.zeros(16)
    for wx, wy, hit in WINDOWS:
        belief.update(wx, wy, (1.5, 1.5), hit, duration_s=1.0)
        for i in range(16):
            p = _hand_p_hit(cfg, (belief.x[i], belief.y[i]), belief.theta[i], belief.g[i], zip(wx, wy), (1.5, 1.5))
            expected[i] += power * math.log(p if hit else 1.0 - p)
    posterior = np.exp(expected - expected.max())
    posterior /= posterior.sum()
    np.testing.assert_allclose(belief.weights, posterior, rtol=1e-9, atol=1e-15)
    # The evidence decides: the windows are not all alike under the hypotheses.
    assert posterior.max() > 5 * posterior.min()
    assert (belief.n_windows, belief.n_hits) == (3, 2)


def test_the_update_sums_over_the_hidden_wander_as_a_markov_chain():
    cfg = InfotaxisConfig(n_particles=16, wander_states=3, wander_deg=5.0, wander_time_s=4.0, resample_ess=1e-9, explore_fraction=0.0,
                          likelihood_power=1.0)  # fmt: skip
    belief = _grid_belief(cfg)
    deltas = np.radians([-10.0, 0.0, 10.0])
    prior = np.exp(-0.5 * np.array([4.0, 0.0, 4.0]))
    prior /= prior.sum()
    durations = (1.0, 2.5, 1.0)
    log_like = np.zeros(16)
    alpha = np.tile(prior, (16, 1))
    for (wx, wy, hit), dt in zip(WINDOWS, durations):
        belief.update(wx, wy, (1.5, 1.5), hit, duration_s=dt)
        stay = math.exp(-dt / 4.0)
        for i in range(16):
            a = stay * alpha[i] + (1.0 - stay) * prior
            for q, delta in enumerate(deltas):
                p = _hand_p_hit(cfg, (belief.x[i], belief.y[i]), belief.theta[i] + delta, belief.g[i], zip(wx, wy), (1.5, 1.5))
                a[q] *= p if hit else 1.0 - p
            log_like[i] += math.log(a.sum())
            alpha[i] = a / a.sum()
    posterior = np.exp(log_like - log_like.max())
    np.testing.assert_allclose(belief.weights, posterior / posterior.sum(), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(belief.alpha, alpha, rtol=1e-9)
    np.testing.assert_allclose(belief.log_lik - belief.log_lik.max(), log_like - log_like.max(), atol=1e-9)


def test_one_lucky_puff_moves_the_belief_a_bounded_factor():
    cfg = InfotaxisConfig(n_particles=16, wander_states=1, resample_ess=1e-9, explore_fraction=0.0)
    belief = _grid_belief(cfg)
    # A hit no hypothesis explains (far to the side): every weight is multiplied by the false-alarm floor
    # alike, so the belief does not move at all.
    before = belief.weights.copy()
    belief.update((300.0, 300.5), (200.0, 200.0), (1.5, 1.5), True, duration_s=1.0)
    np.testing.assert_allclose(belief.weights, before, rtol=1e-12)
    # A hit that only some explain: their weight grows by at most ((1 - eps_miss) / eps_fa)^kappa.
    belief.update((130.0, 130.5), (3.0, 3.0), (1.5, 1.5), True, duration_s=1.0)
    ratio = belief.weights / before
    bound = ((1.0 - cfg.miss_floor) / cfg.false_alarm) ** cfg.likelihood_power
    assert 2.0 < ratio.max() / ratio.min() <= bound * (1 + 1e-9)


def test_resampling_keeps_the_particles_in_the_prior_and_the_estimate():
    cfg = InfotaxisConfig(n_particles=400, explore_fraction=0.2)
    belief = ParticleBelief(cfg, AREA)
    rng = np.random.default_rng(3)
    belief.set_particles(200.0 + rng.normal(0, 3, 400), rng.normal(0, 3, 400), rng.normal(0, 0.05, 400))
    for x in np.arange(220.0, 300.0, 2.0):  # along the plume of a source at (200, 0): hits on its axis
        belief.update((x, x + 1.0), (0.0, 0.0), (1.5, 1.5), True, duration_s=1.0)
    belief.resample()
    assert np.all(np.abs(belief.theta) <= belief.theta_max) and np.all(AREA.contains(p) for p in zip(belief.x, belief.y))
    assert np.all(belief.log_w == 0.0)
    ex, ey = belief.estimate(6.0)
    assert abs(ex - 200.0) < 3.0 and abs(ey) < 2.0


def _brute_force(p_hit, w, z0, n, bins):
    """Every outcome sequence of the first ``n`` windows: P(outcome) and the posterior over cells of the
    outcome 'first window whose state differs from z0, or none'."""
    outcomes = {}
    for seq in itertools.product((False, True), repeat=n):
        like = np.prod(np.where(np.array(seq), p_hit[:, :n], 1.0 - p_hit[:, :n]), axis=1)
        changed = [j for j in range(n) if seq[j] != z0]
        key = changed[0] if changed else "none"
        outcomes[key] = outcomes.get(key, 0.0) + w * like
    return outcomes


def _entropy(p):
    p = p[p > 0]
    return float(-(p * np.log(p)).sum())


@pytest.mark.parametrize("z0", [False, True])
def test_the_information_is_the_expected_entropy_drop_by_brute_force(z0):
    rng = np.random.default_rng(7)
    p_hit = rng.uniform(0.02, 0.98, size=(6, 5))
    w = rng.uniform(size=6)
    w /= w.sum()
    bins = np.array([0, 0, 1, 2, 2, 3])
    ends = np.array([2, 3, 5])
    info, probs = k.first_change_information(p_hit, w, z0, ends, bins, 4)
    prior_cells = np.bincount(bins, weights=w)
    for j, n in enumerate(ends):
        outcomes = _brute_force(p_hit, w, z0, n, bins)
        expected = sum(
            joint.sum() * _entropy(np.bincount(bins, weights=joint, minlength=4) / joint.sum()) for joint in outcomes.values()
        )
        assert info[j] == pytest.approx(_entropy(prior_cells) - expected, abs=1e-12)
        assert probs[5 + j] == pytest.approx(outcomes["none"].sum(), abs=1e-12)
        for key, joint in outcomes.items():
            if key != "none":
                assert probs[key] == pytest.approx(joint.sum(), abs=1e-12)


def test_the_space_aware_value_is_its_brute_force_expectation():
    rng = np.random.default_rng(11)
    p_hit = rng.uniform(0.05, 0.95, size=(5, 4))
    w = rng.uniform(size=5)
    w /= w.sum()
    sx, sy = rng.uniform(0, 20, 5), rng.uniform(0, 20, 5)
    wx, wy = np.arange(4.0) * 2.0, np.zeros(4)
    bins, n_bins, cell, scale = np.array([0, 1, 1, 2, 3]), 4, 2.0, 0.5
    ends = np.array([1, 4])

    def value(u, rx, ry):
        dist = float(np.dot(u, np.hypot(sx - rx, sy - ry))) / cell
        h = _entropy(np.bincount(bins, weights=u, minlength=n_bins)) / math.log(2.0) + scale
        v = dist + 2.0 ** (h - 1.0) - 0.5
        return math.log2(v) if v > 1.0 else v - 1.0

    got = k.first_change_space_value(p_hit, w, False, ends, sx, sy, wx, wy, bins, n_bins, cell, scale)
    for j, n in enumerate(ends):
        total = 0.0
        for key, joint in _brute_force(p_hit, w, False, n, bins).items():
            at = n - 1 if key == "none" else key
            total += joint.sum() * value(joint / joint.sum(), wx[at], wy[at])
        assert got[j] == pytest.approx(total, abs=1e-12)
    assert k.space_value(w, sx, sy, 0.0, 0.0, bins, n_bins, cell, scale) == pytest.approx(value(w, 0.0, 0.0), abs=1e-12)


def test_legs_turn_on_the_turning_circle_and_stay_inside_the_area():
    cfg = InfotaxisConfig(n_headings=4, leg_lengths_m=(20.0, 60.0), area_margin_m=10.0)
    planes = area_planes(AREA)
    legs = candidate_legs(250.0, 0.0, 0.0, cfg, planes, 3.0)
    r = cfg.turn_radius_m
    back = int(np.argmin(np.abs(np.cos(legs.headings) + 1.0)))  # heading pi: a U-turn, 2 r to the side
    s_end = np.hypot(np.diff(legs.ex[back], prepend=250.0), np.diff(legs.ey[back], prepend=0.0))
    assert legs.lengths_m[back][-1] == pytest.approx(math.pi * r + 60.0)
    arc_window = int(math.pi * r // cfg.window_m)
    assert abs(legs.ey[back][arc_window]) == pytest.approx(2 * r, abs=0.2)
    assert np.all(s_end <= cfg.window_m + 1e-9)
    # Near the area's edge the leg toward it is cut at the margin; one with no room is left out.
    legs = candidate_legs(480.0, 0.0, 0.0, cfg, planes, 3.0)
    assert not np.any(np.isclose(legs.headings, 0.0))
    legs = candidate_legs(455.0, 0.0, 0.0, cfg, planes, 3.0)
    ahead = int(np.argmin(np.abs(legs.headings)))
    assert legs.lengths_m[ahead][-1] == pytest.approx(35.0)


def test_a_belief_split_across_the_flow_is_best_searched_across_it():
    cfg = InfotaxisConfig(n_particles=400, n_headings=8, n_score_particles=200)
    belief = ParticleBelief(cfg, AREA)
    rng = np.random.default_rng(5)
    side = np.where(np.arange(400) % 2 == 0, 20.0, -20.0)
    belief.set_particles(150.0 + rng.normal(0, 5, 400), side + rng.normal(0, 1, 400), np.zeros(400))
    legs = candidate_legs(250.0, 0.0, math.pi, cfg, area_planes(AREA), 3.0)
    decision = choose_leg(belief, legs, False, (250.0, 0.0), cfg)
    assert abs(math.sin(decision.heading_rad)) > 0.6, math.degrees(decision.heading_rad)
    space = choose_leg(belief, legs, False, (250.0, 0.0), dataclasses.replace(cfg, score="space_aware"))
    assert math.isfinite(space.score)


def test_a_belief_the_windows_refute_is_drawn_again_from_the_hits():
    cfg = InfotaxisConfig(n_particles=1000, explore_fraction=0.0, resample_ess=1e-9)
    belief = ParticleBelief(cfg, AREA)
    assert not belief.redraw()  # no hit yet: nothing to draw from
    rng = np.random.default_rng(4)
    # Concentrated 60 m up-flow of a source at (200, 0) whose plume the hits trace, from 205 m to 259 m on its
    # axis, with misses across the flow between the two: every particle loses alike and the belief stays.
    belief.set_particles(140.0 + rng.normal(0, 0.5, 1000), rng.normal(0, 0.5, 1000), np.zeros(1000))
    for x in (160.0, 175.0, 190.0, 196.0):
        for y in np.arange(-20.0, 20.0, 2.0):
            belief.update((x, x), (y, y + 1.0), (1.5, 1.5), False, duration_s=1.0)
    for x in np.arange(205.0, 260.0, 2.0):
        belief.update((x, x + 1.0), (0.0, 0.0), (1.5, 1.5), True, duration_s=1.0)
    for x in (225.0, 245.0):  # across it: a plume as narrow as a near source's
        for y in (-10.0, -8.0, -6.0, 5.0, 7.0, 9.0):
            belief.update((x, x), (y, y + 1.0), (1.5, 1.5), False, duration_s=1.0)
    assert belief.mass_within((200.0, 0.0), 5.0) == 0.0 and math.dist(belief.mean(), (140.0, 0.0)) < 2.0
    assert belief.redraw() and belief.n_redraws == 1
    assert np.all(np.abs(belief.theta) <= belief.theta_max)
    estimate = belief.estimate(6.0)
    assert math.dist(estimate, (200.0, 0.0)) < 3.0, estimate
    assert belief.mass_within((200.0, 0.0), 5.0) > 0.5


def test_a_window_out_of_every_wander_states_reach_reads_what_each_state_gives():
    """The one test over every wander state at once skips a window only where each state's own reading is the
    floor: the per-state readings, skip or none, are the same numbers."""
    cfg = InfotaxisConfig(wander_states=5, wander_deg=6.0)
    m = model_array(cfg)
    deltas, _ = wander_states(cfg)
    cdel, sdel = np.cos(deltas), np.sin(deltas)
    sin_w, cos_w = float(np.sin(deltas.max())), float(np.cos(deltas.max()))
    rng = np.random.default_rng(3)
    skipped = reached = caught = 0
    out, wrong = np.empty(len(deltas)), np.empty(len(deltas))
    for _ in range(4000):
        theta, g = rng.uniform(-0.3, 0.3), rng.uniform(0.5, 2.0)
        d = rng.uniform(-5.0, 300.0)  # the window's centre: along the flow, and across it out to past the cutoff
        sigma = math.sqrt(m[k.SIG0SQ] + m[k.TWOK_U] * g * max(d, 0.0) + m[k.BETASQ] * max(d, 0.0) ** 2)
        c = rng.choice([-1.0, 1.0]) * rng.uniform(0.0, 8.0 * sigma + 0.3 * abs(d))
        cx, cy = d * math.cos(theta) - c * math.sin(theta), d * math.sin(theta) + c * math.cos(theta)
        wx = cx + rng.uniform(-1.0, 1.0, 4)
        wy = cy + rng.uniform(-1.0, 1.0, 4)
        wv = np.full(4, 1.5)
        rad = float(np.hypot(wx - cx, wy - cy).max())
        args = (cdel, sdel, sin_w, cos_w, wx, wy, wv, 0, 4, cx, cy, rad, m)
        ct, st = math.cos(theta), math.sin(theta)
        k.window_state_probabilities(0.0, 0.0, ct, st, g, *args, out)
        each = [
            k.window_hit_probability(0.0, 0.0, ct * cq - st * sq, st * cq + ct * sq, g, wx, wy, wv, 0, 4, m)
            for cq, sq in zip(cdel, sdel)
        ]  # each state's direction as the kernel turns it
        np.testing.assert_array_equal(out, each)
        if k._out_of_reach(cx, cy, ct, st, g, rad, sin_w, cos_w, m):
            skipped += 1
        elif max(each) > m[k.EPS_FA]:
            reached += 1
        # A bound that forgot the wander (w = 0) would skip windows that a turned state reaches.
        k.window_state_probabilities(0.0, 0.0, ct, st, g, cdel, sdel, 0.0, 1.0, *args[4:], wrong)
        caught += not np.array_equal(wrong, each)
    assert skipped > 200 and reached > 2000 and caught > 500  # both kinds drawn, and the check has teeth
