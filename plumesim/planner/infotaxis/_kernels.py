"""numba kernels of ``infotaxis``: the hit model, the belief's update and moves, and the legs' scores.

A source hypothesis is a particle ``(x_s, y_s, theta)`` in the plume frame: the source's position
and the mean direction the plume develops in (theta off the frame's x axis); the plume's wander
about that direction is a hidden state of each particle (:func:`update_log_weights`).
An observation window is a run of sub-points ``(x, y, v)``: where along the window the model is
read, and the volume the sensors sweep there (m^3). The model is a float array laid out by the
indices below (:func:`plumesim.planner.infotaxis.model.model_array` fills it):

- a sub-point at along-flow distance ``d`` and cross distance ``c`` from the source expects
  ``v R / (2 pi U sigma sigma_z) exp(-c^2 / (2 sigma^2))`` particles within reach, with
  ``sigma^2 = sigma_0^2 + 2 K_h d / U + (beta d)^2`` and ``sigma_z^2 = sigma_0^2 + 2 K_z d / U``;
  up-flow of the source (``d < 0``) the release volume's tail, ``exp(-d^2 / (2 sigma_0^2))`` more,
  and nothing past ``d0`` (where that tail is below ``exp(-30)``);
- a window with lambda expected particles detects with probability
  ``eps_fa + (1 - eps_fa - eps_miss) (1 - exp(-lambda))``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

D0, SIG0SQ, TWOK_U, BETASQ, SIGZ0SQ, TWOKZ_U, RATE, EPS_FA, CORE, GMAX, POWER = range(11)
MODEL_SIZE = 11
_CUTOFF = 30.0
"""Exponents beyond this (a particle count below exp(-30) of the peak's) count as no tracer."""


@njit(cache=True, inline="always")
def window_hit_probability(xs, ys, c, s, g, wx, wy, wv, i0, i1, m):
    """P(a hit in the window of sub-points ``i0:i1``) for the source ``(xs, ys)`` with flow direction (c, s)
    in a current ``1 / g`` times the model's."""
    lam = 0.0
    for j in range(i0, i1):
        dx = wx[j] - xs
        dy = wy[j] - ys
        d = dx * c + dy * s
        if d <= -m[D0]:
            continue
        cross = -dx * s + dy * c
        if d > 0.0:
            dp = d
            e = 0.0
        else:  # up-flow of the source's centre: the tail of its release volume and puffs
            dp = 0.0
            e = d * d / (2.0 * m[SIG0SQ])
        var = m[SIG0SQ] + m[TWOK_U] * g * dp + m[BETASQ] * dp * dp
        e += cross * cross / (2.0 * var)
        if e > _CUTOFF:
            continue
        varz = m[SIGZ0SQ] + m[TWOKZ_U] * g * dp
        lam += wv[j] * m[RATE] * g / math.sqrt(var * varz) * math.exp(-e)
    if lam == 0.0:  # no tracer within reach: the floor (what the formula gives, without its exp)
        return m[EPS_FA]
    return m[EPS_FA] + m[CORE] * (1.0 - math.exp(-lam))


@njit(cache=True, inline="always")
def _out_of_reach(dx, dy, c, s, g, rad, sin_w, cos_w, m):
    """Whether a window (its centre ``dx, dy`` from the source, its radius ``rad``) is out of reach of the
    plume under every direction within ``w`` of (c, s) (``sin_w, cos_w``, 0 <= w <= pi / 2): the test of
    :func:`window_state_probabilities` passes for each such direction, bounded over all of them at once
    (its along-flow distance at most ``d_hi``, its cross distance at least ``c_lo``)."""
    a = dx * c + dy * s
    b = abs(-dx * s + dy * c)
    d_hi = (a if a >= 0.0 else a * cos_w) + b * sin_w + rad
    slack = 1e-9 * (abs(a) + b + rad + 1.0)  # the per-direction test's rounding, on the side of testing
    if d_hi + slack <= -m[D0]:
        return True
    c_lo = b * cos_w - abs(a) * sin_w - rad - slack
    if c_lo <= 0.0:
        return False
    dp = max(d_hi + slack, 0.0)
    var = m[SIG0SQ] + m[TWOK_U] * g * dp + m[BETASQ] * dp * dp
    return c_lo * c_lo > 2.0 * _CUTOFF * var * (1.0 + 1e-9)


@njit(cache=True, inline="always")
def window_state_probabilities(xs, ys, ct, st, g, cdel, sdel, sin_w, cos_w, wx, wy, wv, i0, i1, cx, cy, rad, m, out):
    """P(a hit in the window) under each wander state q (the direction theta + delta_q, from its cosine and
    sine ``ct, st`` and the states' ``cdel, sdel``, all within ``w`` of theta: ``sin_w, cos_w``), into ``out``.
    A state whose plume cannot reach the window (its centre ``cx, cy`` and radius ``rad`` farther up-flow
    than d0 or wider than the cutoff) reads the false-alarm floor without its sub-points: the same value
    that they would give; a window out of every state's reach (:func:`_out_of_reach`) is not tested state
    by state."""
    dx = cx - xs
    dy = cy - ys
    if _out_of_reach(dx, dy, ct, st, g, rad, sin_w, cos_w, m):
        for q in range(len(cdel)):
            out[q] = m[EPS_FA]
        return
    for q in range(len(cdel)):
        c = ct * cdel[q] - st * sdel[q]
        s = st * cdel[q] + ct * sdel[q]
        d = dx * c + dy * s
        if d + rad <= -m[D0]:
            out[q] = m[EPS_FA]
            continue
        gap = abs(-dx * s + dy * c) - rad
        if gap > 0.0:  # every sub-point at least gap across, at most d + rad along: the widest plume it can meet
            dp = max(d + rad, 0.0)
            var = m[SIG0SQ] + m[TWOK_U] * g * dp + m[BETASQ] * dp * dp
            if gap * gap > 2.0 * _CUTOFF * var:
                out[q] = m[EPS_FA]
                continue
        out[q] = window_hit_probability(xs, ys, c, s, g, wx, wy, wv, i0, i1, m)


@njit(cache=True)
def _wander_bound(cdel, sdel):
    """(sin w, cos w) of the largest wander offset ``w`` (the offsets within +-pi / 2)."""
    sin_w, cos_w = 0.0, 1.0
    for q in range(len(cdel)):
        sin_w = max(sin_w, abs(sdel[q]))
        cos_w = min(cos_w, cdel[q])
    return sin_w, cos_w


@njit(cache=True, inline="always")
def _powered(like, power):
    return like if power == 1.0 else like**power


@njit(cache=True, inline="always")
def _forward(alpha_row, probs, prior, stay, hit, m, floor_like):
    """One hidden-Markov forward step of one particle: relax, weight (by the likelihood to ``m[POWER]``),
    normalise; returns the window's likelihood. ``floor_like`` is the false-alarm floor's likelihood to
    that power, for this window's hit or miss."""
    total = 0.0
    eps = m[EPS_FA]
    for q in range(len(prior)):
        a = stay * alpha_row[q] + (1.0 - stay) * prior[q]
        if probs[q] == eps:
            a *= floor_like
        else:
            a *= _powered(probs[q] if hit else 1.0 - probs[q], m[POWER])
        alpha_row[q] = a
        total += a
    for q in range(len(prior)):
        alpha_row[q] /= total
    return total


@njit(cache=True)
def _floor_likes(m):
    """The false-alarm floor's likelihood of a miss and of a hit, to ``m[POWER]``."""
    return _powered(1.0 - m[EPS_FA], m[POWER]), _powered(m[EPS_FA], m[POWER])


@njit(cache=True)
def update_log_weights(px, py, pc, ps, pg, alpha, cdel, sdel, prior, stay, logw, loglik, wx, wy, wv, centre, hit, m):
    """Bayes' rule for one window, over each particle's hidden wander.

    ``alpha`` (particles, states) is each particle's distribution over the plume's direction offsets
    (their cosines and sines ``cdel, sdel``): it first relaxes toward ``prior`` (``alpha <- stay alpha +
    (1 - stay) prior``, a Markov chain), then each state is weighted by P(hit or miss | source, theta +
    delta); the particle's log weight gains the log of the window's likelihood summed over the states (a
    hidden Markov model's forward step), and ``alpha`` becomes the states' posterior; ``loglik``, each
    particle's log-likelihood of every window so far, gains it too. ``centre`` is the window's (x, y, radius)."""
    n = len(wx)
    probs = np.empty(len(prior))
    sin_w, cos_w = _wander_bound(cdel, sdel)
    floor_like = _floor_likes(m)[1 if hit else 0]
    for i in range(len(px)):
        window_state_probabilities(
            px[i], py[i], pc[i], ps[i], pg[i], cdel, sdel, sin_w, cos_w, wx, wy, wv, 0, n,
            centre[0], centre[1], centre[2], m, probs,
        )  # fmt: skip
        gain = math.log(_forward(alpha[i], probs, prior, stay, hit, m, floor_like))
        logw[i] += gain
        loglik[i] += gain


@njit(cache=True)
def reachable_windows(centres, box, thmax, m):
    """Which windows (rows of ``centres``: x, y, radius) a hypothesis in ``box`` (x0, x1, y0, y1) with a
    direction within ``thmax`` of the x axis (wander included) can reach: the others read the false-alarm
    floor under every such hypothesis and every wander state."""
    out = np.zeros(len(centres), dtype=np.bool_)
    x0, x1, y0, y1 = box[0], box[1], box[2], box[3]
    ct, st = math.cos(thmax), math.sin(thmax)
    for w in range(len(centres)):
        x, y, rad = centres[w, 0], centres[w, 1], centres[w, 2]
        ymax = max(abs(y - y0), abs(y - y1))
        xmax = max(abs(x - x0), abs(x - x1))
        along = x - x0
        d_hi = (along if along >= 0.0 else along * ct) + ymax * st + rad
        if d_hi <= -m[D0]:
            continue
        gap = y0 - y if y < y0 else (y - y1 if y > y1 else 0.0)
        c_lo = gap * ct - xmax * st - rad
        dp = max(d_hi, 0.0)
        var = m[SIG0SQ] + m[TWOK_U] * m[GMAX] * dp + m[BETASQ] * dp * dp
        if c_lo > 0.0 and c_lo * c_lo > 2.0 * _CUTOFF * var:
            continue
        out[w] = True
    return out


@njit(cache=True)
def history_log_likelihood(px, py, pc, ps, pg, cdel, sdel, prior, wx, wy, wv, offsets, centres, hits, stays, use, m):
    """Each hypothesis's log-likelihood of the stored windows (window w's sub-points ``offsets[w]:offsets[w+1]``,
    its (x, y, radius) ``centres[w]``, its hit and ``stay``), the wander starting from its prior, over the
    windows marked in ``use`` (the others read alike under every hypothesis concerned; only their time
    passes): (log-likelihood, the wander's posterior)."""
    n_states = len(prior)
    ll = np.zeros(len(px))
    alpha = np.empty((len(px), n_states))
    probs = np.empty(n_states)
    sin_w, cos_w = _wander_bound(cdel, sdel)
    floor_miss, floor_hit = _floor_likes(m)
    for i in range(len(px)):
        for q in range(n_states):
            alpha[i, q] = prior[q]
        stay = 1.0
        for w in range(len(hits)):
            stay *= stays[w]
            if not use[w]:
                continue
            window_state_probabilities(
                px[i], py[i], pc[i], ps[i], pg[i], cdel, sdel, sin_w, cos_w, wx, wy, wv, offsets[w], offsets[w + 1],
                centres[w, 0], centres[w, 1], centres[w, 2], m, probs,
            )  # fmt: skip
            floor_like = floor_hit if hits[w] else floor_miss
            ll[i] += math.log(_forward(alpha[i], probs, prior, stay, hits[w], m, floor_like))
            stay = 1.0
        if stay < 1.0:
            for q in range(n_states):
                alpha[i, q] = stay * alpha[i, q] + (1.0 - stay) * prior[q]
    return ll, alpha


@njit(cache=True)
def systematic_indices(weights, n, u0):
    """``n`` indices drawn by systematic resampling of the normalised ``weights`` with offset ``u0`` in [0, 1)."""
    out = np.empty(n, dtype=np.int64)
    j = 0
    cum = weights[0]
    last = len(weights) - 1
    for k in range(n):
        u = (k + u0) / n
        while cum < u and j < last:
            j += 1
            cum += weights[j]
        out[k] = j
    return out


@njit(cache=True)
def leg_hit_probabilities(sx, sy, sth, sg, lx, ly, lv, n_sub, m):
    """P(hit) of every window of every candidate leg under every scoring particle: (legs, particles, windows).

    ``lx, ly, lv`` are (legs, windows * n_sub): each leg's windows' sub-points in order."""
    n_leg, n_pts = lx.shape
    n_win = n_pts // n_sub
    out = np.empty((n_leg, len(sx), n_win))
    for i in range(len(sx)):
        c, s = math.cos(sth[i]), math.sin(sth[i])
        for h in range(n_leg):
            hx, hy, hv = lx[h], ly[h], lv[h]
            for k in range(n_win):
                out[h, i, k] = window_hit_probability(sx[i], sy[i], c, s, sg[i], hx, hy, hv, k * n_sub, (k + 1) * n_sub, m)
    return out


@njit(cache=True)
def _xlogx(p):
    return p * math.log(p) if p > 0.0 else 0.0


@njit(cache=True)
def first_change_information(p_hit, weights, z0, ends, bins, n_bins):
    """The mutual information (nats) between the source's cell and the outcome of each prefix of one leg.

    The outcome of a leg of ``ends[j]`` windows is the first window whose state (hit or miss) differs
    from ``z0`` (the last window's), or none: the leg ends there and the next is chosen. With the
    windows independent given the hypothesis, ``I = H(O) - H(O | G)`` for G the cell ``bins[i]`` of
    each hypothesis: the expected drop of the entropy of the belief over the source's cells (the flow
    direction, its wander and the current's speed are averaged out within a cell). ``p_hit`` is
    (particles, windows); ``weights`` sum to 1. Returns (information, P(outcome)): P(first change at k)
    for each window k, then P(no change) for each prefix."""
    n_s, n_win = p_hit.shape
    n_end = len(ends)
    last = ends[n_end - 1]
    p_cell = np.zeros((n_bins, last))
    s_cell = np.zeros((n_bins, n_end))
    w_cell = np.zeros(n_bins)
    for i in range(n_s):
        w = weights[i]
        g = bins[i]
        w_cell[g] += w
        surv = 1.0
        j = 0
        for k in range(last):
            q = p_hit[i, k] if z0 else 1.0 - p_hit[i, k]
            p_cell[g, k] += w * surv * (1.0 - q)
            surv *= q
            while j < n_end and ends[j] == k + 1:
                s_cell[g, j] += w * surv
                j += 1
    p_bar = np.zeros(n_win)
    s_bar = np.zeros(n_end)
    cond = np.zeros(n_end)
    for g in range(n_bins):
        if w_cell[g] <= 0.0:
            continue
        ent = 0.0
        j = 0
        for k in range(last):
            p_bar[k] += p_cell[g, k]
            ent -= w_cell[g] * _xlogx(p_cell[g, k] / w_cell[g])
            while j < n_end and ends[j] == k + 1:
                s_bar[j] += s_cell[g, j]
                cond[j] += ent - w_cell[g] * _xlogx(s_cell[g, j] / w_cell[g])
                j += 1
    info = np.empty(n_end)
    marg = 0.0
    j = 0
    for k in range(last):
        marg -= _xlogx(p_bar[k])
        while j < n_end and ends[j] == k + 1:
            info[j] = marg - _xlogx(s_bar[j]) - cond[j]
            j += 1
    probs = np.concatenate((p_bar, s_bar))
    return info, probs


@njit(cache=True)
def _space_value(u, sx, sy, rx, ry, bins, n_bins, cell, log2_scale):
    """log2(D + 2^(H - 1) - 1/2) of the weights ``u`` (summing to 1) seen from (rx, ry) (Loisy and Eloy 2022):
    D the expected distance in cells, H the entropy in bits over cells."""
    acc = np.zeros(n_bins)
    dist = 0.0
    for i in range(len(u)):
        if u[i] > 0.0:
            dist += u[i] * math.sqrt((sx[i] - rx) ** 2 + (sy[i] - ry) ** 2)
            acc[bins[i]] += u[i]
    ent = 0.0
    for b in range(n_bins):
        ent -= _xlogx(acc[b])
    h_bits = ent / math.log(2.0) + log2_scale
    value = dist / cell + 2.0 ** (h_bits - 1.0) - 0.5
    return math.log2(value) if value > 1.0 else value - 1.0


@njit(cache=True)
def first_change_space_value(p_hit, weights, z0, ends, sx, sy, wx, wy, bins, n_bins, cell, log2_scale):
    """The expected space-aware value after each prefix of one leg, over the same outcomes as
    :func:`first_change_information`; ``wx, wy`` are where the vehicle is at the end of each window."""
    n_s, n_win = p_hit.shape
    n_end = len(ends)
    last = ends[n_end - 1]
    surv = np.ones(n_s)
    u = np.empty(n_s)
    expected_change = np.zeros(last + 1)
    out = np.zeros(n_end)
    j = 0
    for k in range(last):
        total = 0.0
        for i in range(n_s):
            q = p_hit[i, k] if z0 else 1.0 - p_hit[i, k]
            u[i] = weights[i] * surv[i] * (1.0 - q)
            total += u[i]
            surv[i] *= q
        if total > 0.0:
            for i in range(n_s):
                u[i] /= total
            expected_change[k + 1] = expected_change[k] + total * _space_value(
                u, sx, sy, wx[k], wy[k], bins, n_bins, cell, log2_scale
            )
        else:
            expected_change[k + 1] = expected_change[k]
        while j < n_end and ends[j] == k + 1:
            none = 0.0
            for i in range(n_s):
                u[i] = weights[i] * surv[i]
                none += u[i]
            value = 0.0
            if none > 0.0:
                for i in range(n_s):
                    u[i] /= none
                value = none * _space_value(u, sx, sy, wx[k], wy[k], bins, n_bins, cell, log2_scale)
            out[j] = expected_change[k + 1] + value
            j += 1
    return out


@njit(cache=True)
def space_value(weights, sx, sy, rx, ry, bins, n_bins, cell, log2_scale):
    """The space-aware value of the belief ``weights`` now, seen from the vehicle at (rx, ry)."""
    return _space_value(weights, sx, sy, rx, ry, bins, n_bins, cell, log2_scale)
